"""The metarender / Mitsuba 3 side-by-side of issue 11: matched scenes, timed renders, errors.

    python bench/mitsuba_scene.py write OUT_DIR --mesh killeroo|dragon [--res N]
    python bench/mitsuba_scene.py mitsuba XML OUT.exr --variant V --sampler S --spp N
                                  [--seed K] [--passes P] [--warmup] [--threads T]
    python bench/mitsuba_scene.py bench WORK_DIR --mesh NAME --bin METARENDER [--res N]
                                  [--rounds R] [--ref-spp N] [--threads T]
    python bench/mitsuba_scene.py rmse IMAGE REFERENCE

`write` puts `metarender.toml` and `mitsuba.xml` into OUT_DIR: the mesh (diffuse 0.7, flat
shaded), a ground quad (diffuse 0.5), a small sphere light (radiance 2000, in view), a constant
environment of 0.25, N x N (default 512), the Killeroo room's camera. metarender's 4 bounces
are Mitsuba's `max_depth` 5 (Mitsuba counts the camera segment). Both sample pixels uniformly
over the pixel square (box filter of radius 0.5, pixel centres at +0.5) with row 0 at the top;
the sample count and the sampler are left to the command line.

`mitsuba` renders one Mitsuba job (run by `bench`, one process per render so that the jobs
interleave with metarender's): it loads the scene (not timed), renders it once untimed first
with `--warmup` (the LLVM variant's JIT compile), then times the render itself, `--passes`
renders with seeds K, K+1, ... averaged (the references), writes the EXR and prints one line
`RESULT {json}`.

`bench` is the whole side-by-side for one mesh (bench/mitsuba.sh runs it): samples/s of each
renderer over interleaved rounds, each renderer's own reference (cached under .bench/refs/),
the equal-time error, and the image means; it prints a Markdown section on stdout (progress on
stderr). A mesh that is not there (the dragon lives beside the repository) prints a skip line.

`rmse` prints the RMSE of two EXR images (of the matched scene) over all pixels and channels,
and their means, each also without the pixels near the light as in `bench`.
Needs numpy and Mitsuba (Mitsuba also reads and writes the EXR files).
"""

import argparse
import hashlib
import json
import math
import os
import re
import statistics
import subprocess
import sys
import time
from collections import namedtuple
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
REFS = REPO / ".bench" / "refs"

# The Killeroo room (scenes/killeroo.toml): camera, light and floor height.
EYE = (396.735, 54.786, 30.0)
LOOK_AT = (-5.491, 62.760, -110.0)
UP = (0.0, 0.0, 1.0)
FOV = 39.0
LIGHT_CENTER = (150.0, 120.0, 20.0)
LIGHT_RADIUS = 3.0
LIGHT_RADIANCE = 2000.0
FLOOR_Z = -140.0
ENVIRONMENT = 0.25

# The error and mean "without the light" leave out the pixels that can see the sphere light
# (radiance 2000): those within this many pixels of its projected disc. Their few pixels'
# edge noise would otherwise dominate the plain RMSE, and their 2000 the plain mean.
LIGHT_MARGIN_PIXELS = 2.0

# Mitsuba's own best sampler for this scene (the measurement), for its reference.
REF_VARIANT, REF_SAMPLER, REF_PASS_SPP = "llvm_ad_rgb", "multijitter", 256
# The timed renders use seed 1, the references seeds from REF_SEED on: a reference that shared
# the timed render's samples (metarender's first 64 of its Sobol sequence, with the same seed)
# would make that render's error look smaller than it is.
SEED, REF_SEED = 1, 1000


def find_shared(name):
    """`shared/data/NAME` in the nearest ancestor of the repository that has it (../shared
    beside /work/main, ../../shared beside a worktree in /work/wt), or None."""
    for parent in REPO.parents:
        path = parent / "shared" / "data" / name
        if path.is_file():
            return path
    return None


# Each mesh: where its file is (a function: None when absent), its triangle count, and its
# placement as metarender transform steps (pbrt's order: the last step is applied first).
Mesh = namedtuple("Mesh", "find triangles steps")
MESHES = {
    # pbrt's Loop-1 Killeroo, no vertex normals.
    "killeroo": Mesh(
        lambda: REPO / "meshio/tests/data/killeroo-loop1.obj",
        33264,
        [("scale", 0.5), ("rotate", (-60.0, 0.0, 0.0, 1.0)), ("translate", (100.0, 200.0, -140.0))],
    ),
    # The Stanford dragon (shared test data, not in the repository), no vertex normals.
    "dragon": Mesh(
        lambda: find_shared("stanford-dragon.obj"),
        871414,
        [
            ("translate", (0.0, 60.0, -140.0)),
            ("rotate", (90.0, 1.0, 0.0, 0.0)),
            ("scale", 1000.0),
            ("translate", (0.0, -0.0527, 0.0)),
        ],
    ),
}


def log(msg):
    print(msg, file=sys.stderr, flush=True)


# --- the scenes ------------------------------------------------------------------------------


def step_matrix(kind, value):
    """The 4x4 matrix of one transform step (pbrt's Scale, Rotate, Translate)."""
    m = np.eye(4)
    if kind == "scale":
        m[:3, :3] *= value
    elif kind == "translate":
        m[:3, 3] = value
    else:
        angle, *axis = value
        a = np.array(axis) / np.linalg.norm(axis)
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        m[:3, :3] = c * np.eye(3) + s * k + (1 - c) * np.outer(a, a)
    return m


def world_from_object(steps):
    """metarender's composition: world_from_object = step1 · step2 · ..."""
    m = np.eye(4)
    for kind, value in steps:
        m = m @ step_matrix(kind, value)
    return m


def toml_step(kind, value):
    v = list(value) if isinstance(value, tuple) else value
    return "{ %s = %s }" % (kind, v)


def metarender_toml(mesh, path, steps, res):
    transform = ", ".join(toml_step(k, v) for k, v in steps)
    return f"""# Written by bench/mitsuba_scene.py: the issue-11 scene matched with mitsuba.xml.
[render]
width = {res}
height = {res}
spp = 64
max_depth = 4
seed = 1
integrator = "path"

[camera]
eye = {list(EYE)}
look_at = {list(LOOK_AT)}
up = {list(UP)}
fov = {FOV}

[[materials]]
name = "mesh"
type = "diffuse"
reflectance = [0.7, 0.7, 0.7]

[[materials]]
name = "ground"
type = "diffuse"
reflectance = [0.5, 0.5, 0.5]

[[lights]]
type = "sphere"
center = {list(LIGHT_CENTER)}
radius = {LIGHT_RADIUS}
radiance = {LIGHT_RADIANCE}

[[lights]]
type = "environment"
radiance = {ENVIRONMENT}

[[objects]]
type = "quad"
name = "ground"
corner = [-1000.0, -1000.0, {FLOOR_Z}]
edge1 = [2000.0, 0.0, 0.0]
edge2 = [0.0, 2000.0, 0.0]
material = "ground"

# Facet normals, as Mitsuba's face_normals: metarender's default ("smooth") would compute
# area-weighted vertex normals for a mesh without any.
[[objects]]
type = "mesh"
name = "{mesh}"
file = "{path}"
material = "mesh"
shading = "flat"
transform = [{transform}]
"""


def mitsuba_xml(path, steps, res):
    matrix = " ".join(f"{x:.9g}" for x in world_from_object(steps).flatten())

    def vec(v):
        return ", ".join(str(x) for x in v)

    # The camera: `fov_axis` y is metarender's vertical field of view (the image is square
    # anyway); Mitsuba's look-at puts +x of the image on the same side as metarender's
    # forward x up, so neither image is flipped. The box filter of radius 0.5 (Mitsuba's
    # default) samples each pixel's square uniformly, as metarender does.
    return f"""<!-- Written by bench/mitsuba_scene.py: the issue-11 scene matched with metarender.toml. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="sampler" value="independent"/>
    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="{FOV}"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="{vec(EYE)}" target="{vec(LOOK_AT)}" up="{vec(UP)}"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
            <integer name="seed" value="1"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="{res}"/>
            <integer name="height" value="{res}"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>
    <emitter type="constant">
        <rgb name="radiance" value="{ENVIRONMENT}"/>
    </emitter>
    <shape type="sphere">
        <point name="center" value="{vec(LIGHT_CENTER)}"/>
        <float name="radius" value="{LIGHT_RADIUS}"/>
        <emitter type="area">
            <rgb name="radiance" value="{LIGHT_RADIANCE}"/>
        </emitter>
    </shape>
    <!-- [-1, 1]^2 scaled to metarender's 2000 x 2000 quad; two-sided as metarender's diffuse. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1000, 1000, 1"/>
            <translate value="0, 0, {FLOOR_Z}"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="{path}"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <matrix value="{matrix}"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>
        </bsdf>
    </shape>
</scene>
"""


def mesh_path(mesh):
    """The mesh file, or None when it is not on this machine."""
    path = MESHES[mesh].find()
    return path if path is not None and path.is_file() else None


def write(out, mesh, res):
    """Writes both scenes into `out`; returns their paths, or None when the mesh is absent."""
    path = mesh_path(mesh)
    if path is None:
        return None
    steps = MESHES[mesh].steps
    out.mkdir(parents=True, exist_ok=True)
    toml, xml = out / "metarender.toml", out / "mitsuba.xml"
    toml.write_text(metarender_toml(mesh, path, steps, res))
    xml.write_text(mitsuba_xml(path, steps, res))
    return toml, xml


# --- images ----------------------------------------------------------------------------------


def mitsuba_module(variant="scalar_rgb"):
    """Mitsuba in `variant`, quiet but for errors (the samplers' rounding warnings)."""
    import mitsuba as mi

    mi.set_variant(variant)
    mi.set_log_level(mi.LogLevel.Error)
    return mi


def load(path):
    """An EXR as a float64 array (height, width, 3)."""
    mi = mitsuba_module()
    bmp = mi.Bitmap(str(path)).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32)
    return np.array(bmp, dtype=np.float64)


def save(path, image):
    mitsuba_module().Bitmap(np.asarray(image, dtype=np.float32)).write(str(path))


def camera_directions(res):
    """Unit directions through the pixel centres, row 0 at the top: metarender's pinhole
    (src/render/camera.rs), which Mitsuba's look-at camera matches."""
    eye = np.array(EYE)
    forward = np.array(LOOK_AT) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, UP)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    half = math.tan(math.radians(FOV) / 2)
    ndc = (np.arange(res) + 0.5) * 2 / res - 1
    x, y = np.meshgrid(ndc, -ndc)
    d = forward + half * (x[..., None] * right + y[..., None] * up)
    return d / np.linalg.norm(d, axis=2, keepdims=True)


def light_mask(res):
    """True on the pixels that cannot see the sphere light: further from its projected disc
    than LIGHT_MARGIN_PIXELS (in angle, one pixel being the angle at the image centre)."""
    to_light = np.array(LIGHT_CENTER) - np.array(EYE)
    dist = np.linalg.norm(to_light)
    angle = np.arccos(np.clip(camera_directions(res) @ (to_light / dist), -1, 1))
    pixel = 2 * math.tan(math.radians(FOV) / 2) / res
    return angle > math.asin(LIGHT_RADIUS / dist) + LIGHT_MARGIN_PIXELS * pixel


def rmse(a, b, mask=None):
    d2 = (a - b) ** 2
    return math.sqrt((d2[mask] if mask is not None else d2).mean())


def mean(a, mask=None):
    return float((a[mask] if mask is not None else a).mean())


# --- one Mitsuba render (its own process) ----------------------------------------------------


def busy_threads(before, after):
    """Threads of this process that did at least a fifth of the busiest one's CPU work
    between two /proc snapshots: how many threads really rendered."""
    work = [after[t] - before.get(t, 0.0) for t in after]
    top = max(work, default=0.0)
    return sum(1 for w in work if top > 0 and w >= 0.2 * top)


def thread_cpu():
    """CPU seconds of each thread of this process."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            fields = Path(f"/proc/self/task/{tid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[tid] = (int(fields[11]) + int(fields[12])) / tick
    return out


def render_mitsuba(args):
    import drjit as dr

    mi = mitsuba_module(args.variant)
    # N rendering threads in both variants (checked: `threads` in the result counts the
    # threads that did the work). Mitsuba 3.9.1 has no Python Thread.set_thread_count.
    dr.set_thread_count(args.threads)
    t0 = time.perf_counter()
    scene = mi.load_file(str(args.xml), spp=args.spp, sampler=args.sampler)
    loaded = time.perf_counter() - t0
    spp = scene.sensors()[0].sampler().sample_count()

    def once(seed):
        image = mi.render(scene, seed=seed)
        return np.array(image, dtype=np.float64)  # forces the LLVM kernel to run

    if args.warmup:
        once(args.seed)
    before, t0 = thread_cpu(), time.perf_counter()
    total = sum(once(args.seed + k) for k in range(args.passes))
    secs = time.perf_counter() - t0
    threads = busy_threads(before, thread_cpu())
    image = total / args.passes
    save(args.out, image)
    res = image.shape[0] * image.shape[1]
    print("RESULT " + json.dumps({
        "secs": secs, "spp": spp * args.passes, "load_secs": loaded, "threads": threads,
        "msps": res * spp * args.passes / secs / 1e6,
    }), flush=True)


# --- the side-by-side ------------------------------------------------------------------------


def run_metarender(binary, toml, out, spp, threads, seed):
    """Renders with metarender; its own render time (the summary's `rendered in`, without
    load and BVH build) and the whole process's wall time."""
    cmd = [str(binary), "render", str(toml), "-o", str(out), "--spp", str(spp),
           "--threads", str(threads), "--set", f"render.seed={seed}"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"error: {' '.join(cmd)} failed:\n{p.stderr}")
    m = re.search(r"(\d+)x(\d+) at .* rendered in ([0-9.]+) s", p.stderr)
    if not m:
        sys.exit(f"error: no 'WxH at ... rendered in T s' in metarender's summary:\n{p.stderr}")
    pixels, secs = int(m.group(1)) * int(m.group(2)), float(m.group(3))
    return {"secs": secs, "wall": wall, "spp": spp, "msps": pixels * spp / secs / 1e6}


def run_mitsuba(xml, out, variant, sampler, spp, threads, seed, passes, timed):
    """One Mitsuba render in its own process; a timed LLVM render is warmed up first."""
    cmd = [sys.executable, __file__, "mitsuba", str(xml), str(out), "--variant", variant,
           "--sampler", sampler, "--spp", str(spp), "--seed", str(seed),
           "--passes", str(passes), "--threads", str(threads)]
    if timed and variant.startswith("llvm"):
        cmd.append("--warmup")
    p = subprocess.run(cmd, capture_output=True, text=True)
    results = [l for l in p.stdout.splitlines() if l.startswith("RESULT ")]
    if p.returncode != 0 or not results:
        sys.exit(f"error: {' '.join(cmd)} failed:\n{p.stdout}{p.stderr}")
    r = json.loads(results[-1][len("RESULT "):])
    if r["threads"] > threads:
        log(f"warning: {variant} {sampler} rendered on {r['threads']} threads, not {threads}")
    return r


# A renderer in one configuration. metarender has one sampler: multi-jittered film positions,
# shuffled Owen-scrambled Sobol for the rest ("cmj-sobol").
Contender = namedtuple("Contender", "label renderer variant sampler")
METARENDER = Contender("metarender `path`", "metarender", None, "cmj-sobol")


def mitsuba(variant, sampler):
    return Contender(f"Mitsuba `{variant}`", "mitsuba", variant, sampler)


# Samples/s: the table (independent sampler) and the samplers of the equal-time rows.
THROUGHPUT = [
    METARENDER,
    mitsuba("scalar_rgb", "independent"),
    mitsuba("llvm_ad_rgb", "independent"),
    mitsuba("scalar_rgb", "multijitter"),
    mitsuba("llvm_ad_rgb", "multijitter"),
    mitsuba("llvm_ad_rgb", "ldsampler"),
]
# Equal time: Mitsuba's best sampler here (multijitter) on both variants, then LLVM's others.
EQUAL_TIME = [
    METARENDER,
    mitsuba("scalar_rgb", "multijitter"),
    mitsuba("llvm_ad_rgb", "multijitter"),
    mitsuba("llvm_ad_rgb", "ldsampler"),
    mitsuba("llvm_ad_rgb", "independent"),
]


def job_name(c):
    return f"{c.variant or c.renderer}-{c.sampler}"


def render(args, c, scenes, out, spp, seed=SEED, passes=1, timed=True):
    """Renders contender `c` at `spp` (times `passes`, Mitsuba only) into `out`."""
    toml, xml = scenes
    if c.renderer == "metarender":
        return run_metarender(args.bin, toml, out, spp, args.threads, seed)
    return run_mitsuba(xml, out, c.variant, c.sampler, spp, args.threads, seed, passes, timed)


def file_hash(*parts):
    h = hashlib.sha256()
    for p in parts:
        h.update(p.read_bytes() if isinstance(p, Path) else str(p).encode())
        h.update(b"\0")
    return h.hexdigest()[:16]


def mitsuba_version():
    from importlib.metadata import version

    return version("mitsuba")


def reference(args, renderer, scenes, mesh_file):
    """The renderer's own converged image, cached under .bench/refs/ by a hash of what it
    depends on: the scene file, the mesh, the sample count and the renderer itself (the
    metarender binary's bytes; Mitsuba's version). Mitsuba's is LLVM `multijitter`, as
    independent passes of at most REF_PASS_SPP averaged (its wavefront stays small)."""
    REFS.mkdir(parents=True, exist_ok=True)
    spp = args.ref_spp
    if renderer == "metarender":
        key = file_hash(scenes[0], mesh_file, spp, REF_SEED, args.bin)
        path = REFS / f"metarender-{key}.exr"
        job, passes, per_pass = METARENDER, 1, spp
    else:
        key = file_hash(scenes[1], mesh_file, spp, REF_SEED, mitsuba_version(), REF_VARIANT,
                        REF_SAMPLER)
        path = REFS / f"mitsuba-{key}.exr"
        job = mitsuba(REF_VARIANT, REF_SAMPLER)
        per_pass = min(spp, REF_PASS_SPP)
        passes = max(1, spp // per_pass)
    if path.is_file():
        log(f"  reference {path.name}: cached")
    else:
        log(f"  reference {path.name}: {passes * per_pass} spp ...")
        # Written under another name first, so that an interrupted run leaves no reference.
        tmp = path.with_name(path.stem + "-partial.exr")
        r = render(args, job, scenes, tmp, per_pass, seed=REF_SEED, passes=passes, timed=False)
        if tmp.with_suffix(".png").is_file():  # metarender's preview beside its EXR
            tmp.with_suffix(".png").rename(path.with_suffix(".png"))
        tmp.rename(path)
        log(f"    {r['secs']:.1f} s")
    return path


def fit_spp(c, budget_samples):
    """The most samples per pixel within the budget that the sampler takes as given:
    Mitsuba's `multijitter` rounds a count up to a grid, `ldsampler` to a power of two, so
    the count is lowered until what the sampler makes of it fits."""
    n = max(1, int(budget_samples))
    if c.renderer == "metarender":
        return n
    mi = mitsuba_module()
    while n > 1 and mi.load_dict({"type": c.sampler, "sample_count": n}).sample_count() > budget_samples:
        n -= 1
    return mi.load_dict({"type": c.sampler, "sample_count": n}).sample_count()


def fmt_range(xs):
    return f"{statistics.median(xs):.2f} ({min(xs):.2f}–{max(xs):.2f})"


def throughput(args, scenes, work):
    """Each THROUGHPUT job at 64 spp once per round, the renderers interleaved; the results
    of each job by name."""
    runs = {job_name(c): [] for c in THROUGHPUT}
    for rnd in range(args.rounds):
        for c in THROUGHPUT:
            r = render(args, c, scenes, work / f"{job_name(c)}-64.exr", 64)
            runs[job_name(c)].append(r)
            log(f"  round {rnd + 1}/{args.rounds} {job_name(c)}: {r['secs']:.2f} s, "
                f"{r['msps']:.2f} Msamples/s")
    return runs


# One equal-time result.
Row = namedtuple("Row", "c spp secs rmse rmse_masked mean mean_masked")


def equal_time(args, scenes, work, runs, refs, mask):
    """Each EQUAL_TIME contender with the spp its median rate fits into the time metarender
    takes for 64 spp (metarender itself: those 64 spp, rendered by `throughput`); the time
    budget and one Row per contender."""
    rate = {k: statistics.median(r["msps"] for r in v) for k, v in runs.items()}
    mr = job_name(METARENDER)
    budget = statistics.median(r["secs"] for r in runs[mr])
    rows = []
    for c in EQUAL_TIME:
        if c == METARENDER:
            out, r = work / f"{mr}-64.exr", {"secs": budget, "spp": 64}
        else:
            spp = fit_spp(c, budget * rate[job_name(c)] * 1e6 / args.res**2)
            out = work / f"{job_name(c)}-equal.exr"
            r = render(args, c, scenes, out, spp)
            log(f"  equal time {job_name(c)}: {r['spp']} spp in {r['secs']:.2f} s")
        img, ref = load(out), refs[c.renderer]
        rows.append(Row(c, r["spp"], r["secs"], rmse(img, ref), rmse(img, ref, mask),
                        mean(img), mean(img, mask)))
    return budget, rows


def throughput_table(args, runs):
    msps = {k: [r["msps"] for r in v] for k, v in runs.items()}
    mr = job_name(METARENDER)
    mr_rate = statistics.median(msps[mr])
    wall = statistics.median(r["wall"] for r in runs[mr])
    secs = statistics.median(r["secs"] for r in runs[mr])
    lines = [
        f"Samples/s at 64 spp, {args.rounds} round(s), renderers interleaved; median "
        f"(min–max) Msamples/s of the render alone (scene loading excluded; metarender's "
        f"own `rendered in`; Mitsuba `llvm_ad_rgb` after one untimed warm-up render of the "
        f"same job, so its JIT compile is excluded).",
        "",
        "| renderer | sampler | Msamples/s | metarender / this (> 1: metarender faster) |",
        "|---|---|---|---|",
    ]
    for c in THROUGHPUT:
        k = job_name(c)
        ratio = "—" if k == mr else f"{mr_rate / statistics.median(msps[k]):.2f}×"
        lines.append(f"| {c.label} | {c.sampler} | {fmt_range(msps[k])} | {ratio} |")
    lines += [
        "",
        f"metarender's whole process (load, BVH build, render, EXR and PNG written): "
        f"median {wall:.2f} s against {secs:.2f} s of rendering.",
    ]
    return lines


def equal_time_table(args, budget, rows, mask):
    lines = [
        f"Equal time: each contender's spp is what its median rate above fits into "
        f"T = {budget:.2f} s (metarender's 64 spp), rounded down to a count its sampler "
        f"keeps (`multijitter` rounds up to a grid, `ldsampler` to a power of two); "
        f"RMSE against the renderer's own {args.ref_spp}-spp reference (metarender's own; "
        f"Mitsuba's, for both variants, `{REF_VARIANT}` `{REF_SAMPLER}`). \"w/o light\" "
        f"leaves out the {(~mask).sum()} of {mask.size} pixels within {LIGHT_MARGIN_PIXELS:g} "
        f"pixels of the sphere light's disc (radiance 2000), whose edge noise dominates the "
        f"plain RMSE and whose 2000 dominates the plain mean. Efficiency 1/(MSE·time); the "
        f"ratio > 1: metarender more efficient.",
        "",
        "| renderer | sampler | spp | time (s) | RMSE | RMSE w/o light | mean | mean w/o light "
        "| efficiency metarender / this | w/o light |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    m = rows[0]
    for r in rows:
        own = r.c == METARENDER
        eff = "—" if own else f"{(r.rmse**2 * r.secs) / (m.rmse**2 * m.secs):.2f}×"
        eff_masked = "—" if own else f"{(r.rmse_masked**2 * r.secs) / (m.rmse_masked**2 * m.secs):.2f}×"
        lines.append(f"| {r.c.label} | {r.c.sampler} | {r.spp} | {r.secs:.2f} | {r.rmse:.5f} "
                     f"| {r.rmse_masked:.5f} | {r.mean:.4f} | {r.mean_masked:.4f} | {eff} "
                     f"| {eff_masked} |")
    return lines


def match_line(refs, mask):
    """The two references side by side: the check that the scenes match."""
    a, b = refs["metarender"], refs["mitsuba"]
    return [
        f"References: metarender mean {mean(a):.4f} ({mean(a, mask):.4f} w/o light), "
        f"Mitsuba {mean(b):.4f} ({mean(b, mask):.4f} w/o light): metarender / Mitsuba "
        f"= {mean(a) / mean(b):.4f} ({mean(a, mask) / mean(b, mask):.4f} w/o light); "
        f"RMSE between them {rmse(a, b):.5f} ({rmse(a, b, mask):.5f} w/o light; matching "
        f"scenes leave only the references' own noise, about √2 times either one's).",
    ]


def bench(args):
    """The side-by-side for one mesh, printed as a Markdown section."""
    mesh, res = args.mesh, args.res
    title = (f"### {mesh.capitalize()}, {MESHES[mesh].triangles:,} triangles, {res}², "
             f"{args.threads} threads")
    work = Path(args.work) / f"{mesh}-{res}"
    scenes = write(work, mesh, res)
    if scenes is None:
        print(f"{title}\n\nSkipped: no {mesh} mesh on this machine (looked for "
              f"shared/data/stanford-dragon.obj beside the repository).\n", flush=True)
        log(f"{mesh}: mesh not found, skipped")
        return
    runs = throughput(args, scenes, work)
    refs = {k: load(reference(args, k, scenes, mesh_path(mesh))) for k in ("metarender", "mitsuba")}
    mask = light_mask(res)
    budget, rows = equal_time(args, scenes, work, runs, refs, mask)
    lines = [title, ""] + throughput_table(args, runs) + [""]
    lines += equal_time_table(args, budget, rows, mask) + [""] + match_line(refs, mask) + [""]
    print("\n".join(lines), flush=True)


# --- command line ----------------------------------------------------------------------------


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write")
    w.add_argument("out", type=Path)
    w.add_argument("--mesh", choices=MESHES, default="killeroo")
    w.add_argument("--res", type=int, default=512)
    m = sub.add_parser("mitsuba")
    m.add_argument("xml", type=Path)
    m.add_argument("out", type=Path)
    m.add_argument("--variant", required=True)
    m.add_argument("--sampler", required=True)
    m.add_argument("--spp", type=int, required=True)
    m.add_argument("--seed", type=int, default=1)
    m.add_argument("--passes", type=int, default=1)
    m.add_argument("--warmup", action="store_true")
    m.add_argument("--threads", type=int, default=2)
    b = sub.add_parser("bench")
    b.add_argument("work", type=Path)
    b.add_argument("--mesh", choices=MESHES, required=True)
    b.add_argument("--bin", type=Path, required=True)
    b.add_argument("--res", type=int, default=512)
    b.add_argument("--rounds", type=int, default=3)
    b.add_argument("--ref-spp", type=int, default=4096)
    b.add_argument("--threads", type=int, default=2)
    r = sub.add_parser("rmse")
    r.add_argument("image", type=Path)
    r.add_argument("reference", type=Path)
    args = p.parse_args(argv)

    if args.cmd == "write":
        if write(args.out, args.mesh, args.res) is None:
            sys.exit(f"error: no {args.mesh} mesh on this machine")
    elif args.cmd == "mitsuba":
        render_mitsuba(args)
    elif args.cmd == "bench":
        bench(args)
    else:
        a, b = load(args.image), load(args.reference)
        mask = light_mask(a.shape[0])
        print(
            f"rmse {rmse(a, b):.5f} ({rmse(a, b, mask):.5f} w/o light) mean {mean(a):.4f} "
            f"({mean(a, mask):.4f}) reference mean {mean(b):.4f} ({mean(b, mask):.4f})"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
