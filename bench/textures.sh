#!/usr/bin/env bash
# The cost of textures: the same scene rendered with its MTL's image maps and with the maps
# removed (the same `Kd` factors), side by side in one run, ROUNDS times in alternating order.
#
#   bench/textures.sh [BINARY] [ROUNDS]      (default: target/release/metarender, 3)
#
# The scene is generated in a temporary directory: a 512×512 grid (524,288 triangles, with
# `vt`) in 8 groups, each with its own material, and 8 sRGB noise PNGs of 2048² (12 MiB of
# texels each) as `map_Kd` (path integrator, 320×240, 16 spp, under a sky and a sun). It
# prints, per variant, the median load time, the render time (and so samples/s), the texture
# bytes and the peak RSS that `--stats` reports, then the ratios textured / plain.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source bench/common.sh
bin=${1:-target/release/metarender}
rounds=${2:-3}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

python3 - "$dir" <<'PY'
import os, struct, sys, zlib
d = sys.argv[1]
def png(path, w, h):
    raw = b"".join(b"\0" + os.urandom(3 * w) for _ in range(h))
    def chunk(t, data):
        c = struct.pack(">I", len(data)) + t + data
        return c + struct.pack(">I", zlib.crc32(t + data) & 0xffffffff)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 1)))
        f.write(chunk(b"IEND", b""))
groups = 8
for g in range(groups):
    png(f"{d}/tex{g}.png", 2048, 2048)
for variant in ("textured", "plain"):
    with open(f"{d}/{variant}.mtl", "w") as f:
        for g in range(groups):
            f.write(f"newmtl m{g}\nKd 0.8 0.8 0.8\n")
            if variant == "textured":
                f.write(f"map_Kd tex{g}.png\n")
n = 512
for variant in ("textured", "plain"):
    with open(f"{d}/{variant}.obj", "w") as f:
        f.write(f"mtllib {variant}.mtl\n")
        for j in range(n + 1):
            for i in range(n + 1):
                f.write(f"v {i / n * 4 - 2:.6f} 0 {j / n * 4 - 2:.6f}\n")
        for j in range(n + 1):
            for i in range(n + 1):
                f.write(f"vt {i / n * 4:.6f} {j / n * 4:.6f}\n")
        rows = n // groups
        for j in range(n):
            if j % rows == 0:
                f.write(f"usemtl m{j // rows}\n")
            for i in range(n):
                a = j * (n + 1) + i + 1
                b, c, e = a + 1, a + n + 2, a + n + 1
                f.write(f"f {a}/{a} {e}/{e} {c}/{c}\nf {a}/{a} {c}/{c} {b}/{b}\n")
    with open(f"{d}/{variant}.toml", "w") as f:
        f.write(f"""[render]
width = 320
height = 240
spp = 16
max_depth = 3
integrator = "path"

[camera]
eye = [0.0, 2.5, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 50.0

[[lights]]
type = "environment"
radiance = 0.5

[[lights]]
type = "distant"
direction = [-0.3, -1.0, -0.4]
irradiance = 2.0

[[objects]]
type = "mesh"
file = "{variant}.obj"
""")
PY

field() { sed -n "s/.*$1 \([0-9.]*\) s.*/\1/p" | head -1; }
declare -A load render tex rss
for r in $(seq "$rounds"); do
  order="textured plain"; [ $((r % 2)) -eq 0 ] && order="plain textured"
  for v in $order; do
    out=$("$bin" render "$dir/$v.toml" -o "$dir/$v.exr" --stats 2>&1)
    load[$v]+="$(echo "$out" | field 'loaded in') "
    render[$v]+="$(echo "$out" | sed -n 's/.*rendered in \([0-9.]*\) s.*/\1/p') "
    tex[$v]=$(echo "$out" | sed -n 's/.*; textures \([^;]*\); BVH.*/\1/p')
    rss[$v]=$(echo "$out" | sed -n 's/.*peak RSS [0-9.]* B\/triangle (\([^)]*\)).*/\1/p')
  done
done
median() { tr ' ' '\n' | grep . | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
samples=$((320 * 240 * 16))
printf '%-9s %9s %9s %12s %14s %10s\n' variant "load s" "render s" "Msamples/s" "texture bytes" "peak RSS"
for v in textured plain; do
  l=$(echo "${load[$v]}" | median); t=$(echo "${render[$v]}" | median)
  printf '%-9s %9s %9s %12.3f %14s %10s\n' "$v" "$l" "$t" "$(awk -v s=$samples -v t="$t" 'BEGIN{print s/t/1e6}')" "${tex[$v]}" "${rss[$v]}"
done
lt=$(echo "${load[textured]}" | median); lp=$(echo "${load[plain]}" | median)
rt=$(echo "${render[textured]}" | median); rp=$(echo "${render[plain]}" | median)
echo "ratios textured/plain: load $(awk -v a="$lt" -v b="$lp" 'BEGIN{printf "%.2f", a/b}'), render time $(awk -v a="$rt" -v b="$rp" 'BEGIN{printf "%.3f", a/b}') (median of $rounds)"
