#!/usr/bin/env python3
"""Two builds of metarender on a shared machine (docs/benchmarks.md, "Faster shading"): each
scene rendered by the old and the new binary in pairs, the order alternating (old, new), (new,
old), …, until PAIRS pairs ran with the rest of the machine quiet. A pair counts only if, during
each of its renders, the other processes used less than 5 % of a core: the machine's busy time
in /proc/stat over the render, less the render's own CPU (user + system, `/usr/bin/time`).
Prints every render, then per scene the median and range of the pairs' ratios (CPU old/new,
Msamples/s new/old: above 1 is faster), the fastest of each, and whether the last EXRs of the
two binaries are byte-identical but for the provenance in their header (which hashes the PNG).

    bench/paired.py PAIRS OLD_BINARY NEW_BINARY [SCENE.toml …]
    (default scenes: scenes/killeroo.toml scenes/bench-dragon.toml; --threads 2)
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

QUIET = 0.05  # most cores the rest of the machine may use during a render that counts
HZ = os.sysconf("SC_CLK_TCK")


def busy_ticks():
    """The machine's non-idle clock ticks since boot (/proc/stat's first line)."""
    v = [int(x) for x in open("/proc/stat").readline().split()[1:9]]
    return sum(v) - v[3] - v[4]


def exr_without_provenance(path):
    """The bytes of an EXR less the value of its `metarenderSettings` attribute: the render's
    provenance, which holds the hashes of its outputs (the PNG's among them), so that two
    renders of the same pixels compare equal whatever their PNG encoder did."""
    data = open(path, "rb").read()
    at, kept = 8, [data[:8]]
    while data[at] != 0:
        name_end = data.index(b"\0", at)
        type_end = data.index(b"\0", name_end + 1)
        size = int.from_bytes(data[type_end + 1:type_end + 5], "little")
        end = type_end + 5 + size
        if data[at:name_end] != b"metarenderSettings":
            kept.append(data[at:end])
        at = end
    kept.append(data[at:])
    return b"".join(kept)


def render(binary, scene, out):
    """CPU seconds, Msamples/s, and the cores the rest of the machine used meanwhile."""
    t0, w0 = busy_ticks(), time.time()
    cmd = ["/usr/bin/time", "-f", "CPU %U %S", binary, "render", scene, "--threads", "2"]
    p = subprocess.run(cmd + ["-o", out], capture_output=True, text=True, check=True)
    wall, t1 = time.time() - w0, busy_ticks()
    text = p.stdout + p.stderr
    user, system = map(float, re.search(r"CPU ([\d.]+) ([\d.]+)", text).groups())
    rate = float(re.search(r"([\d.]+) Msamples/s", text).group(1))
    return user + system, rate, ((t1 - t0) / HZ - user - system) / wall


def main():
    pairs_wanted, old, new = int(sys.argv[1]), sys.argv[2], sys.argv[3]
    scenes = sys.argv[4:] or ["scenes/killeroo.toml", "scenes/bench-dragon.toml"]
    tmp = tempfile.mkdtemp(prefix="paired-")
    print("start", time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
          "load", " ".join(open("/proc/loadavg").read().split()[:3]), flush=True)
    for scene in scenes:
        name = os.path.basename(scene).removesuffix(".toml")
        exr = {b: os.path.join(tmp, f"{name}-{k}.exr") for k, b in (("old", old), ("new", new))}
        pairs, tries = [], 0
        while len(pairs) < pairs_wanted and tries < 4 * pairs_wanted:
            tries += 1
            order = (old, new) if len(pairs) % 2 == 0 else (new, old)
            pair = {}
            for b in order:
                cpu, rate, other = render(b, scene, exr[b])
                print(f"  {name} {b}: CPU {cpu:.2f} s, {rate:.3f} Msamples/s, "
                      f"others {other:.2f} cores", flush=True)
                if other >= QUIET:
                    break
                pair[b] = (cpu, rate)
            if len(pair) == 2:
                pairs.append(pair)
            else:
                time.sleep(3)
        if not pairs:
            print(f"{name}: no quiet pair in {tries} tries")
            continue
        cpu = [p[old][0] / p[new][0] for p in pairs]
        rate = [p[new][1] / p[old][1] for p in pairs]
        fast = [min(p[b][0] for p in pairs) for b in (old, new)]
        best = [max(p[b][1] for p in pairs) for b in (old, new)]
        same = exr_without_provenance(exr[old]) == exr_without_provenance(exr[new])
        print(f"{name}: {len(pairs)} quiet pairs of {tries}; CPU old/new median "
              f"{statistics.median(cpu):.3f} [{min(cpu):.3f}, {max(cpu):.3f}]; Msamples/s new/old "
              f"median {statistics.median(rate):.3f} [{min(rate):.3f}, {max(rate):.3f}]; fastest "
              f"CPU {fast[0]:.2f} -> {fast[1]:.2f} s; best {best[0]:.3f} -> {best[1]:.3f} "
              f"Msamples/s; EXRs {'byte-identical but the provenance' if same else 'DIFFER'}", flush=True)
    print("end", time.strftime("%H:%M:%S UTC", time.gmtime()),
          "load", " ".join(open("/proc/loadavg").read().split()[:3]))


if __name__ == "__main__":
    main()
