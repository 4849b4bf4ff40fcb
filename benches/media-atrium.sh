#!/usr/bin/env bash
# Media that cost what they cover (docs/benchmarks.md, last section): the atrium of
# benches/atrium.py (69,168 triangles) at 480x270, 8 spp, `path`, with no media, a Luneburg
# lens, a physical cloak hiding a sphere, and both; each binary given renders each scene in
# turn, ROUNDS times. Prints per render the CPU time of the whole process (user + system,
# from /usr/bin/time) and the wall time the renderer reports, then per binary and scene the
# smallest CPU time and its ratio to the scene without media.
#
#   benches/media-atrium.sh ROUNDS BINARY...      (e.g. 3 /tmp/old target/release/metarender)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=$1
shift
dir=out/atrium
python3 benches/atrium.py "$dir" >/dev/null
declare -A best
for round in $(seq "$rounds"); do
    for bin in "$@"; do
        for scene in none lens cloak both; do
            line=$( { /usr/bin/time -f "cpu %U %S" "$bin" render "$dir/$scene.toml" \
                -o "$dir/$scene.exr" --stats; } 2>&1 )
            cpu=$(sed -n 's/^cpu \([0-9.]*\) \([0-9.]*\)$/\1 \2/p' <<<"$line" |
                awk '{ print $1 + $2 }')
            wall=$(sed -n 's/.*rendered in \([0-9.]*\) s.*/\1/p' <<<"$line")
            echo "round $round $bin $scene: cpu $cpu s, rendered in $wall s"
            key="$bin $scene"
            best[$key]=$(awk -v a="$cpu" -v b="${best[$key]:-1e9}" 'BEGIN { print (a < b) ? a : b }')
        done
    done
done
for bin in "$@"; do
    for scene in none lens cloak both; do
        awk -v b="$bin" -v s="$scene" -v t="${best[$bin $scene]}" -v n="${best[$bin none]}" \
            'BEGIN { printf "%s %s: fastest cpu %.2f s, %.2fx the scene without media\n", b, s, t, t / n }'
    done
done
