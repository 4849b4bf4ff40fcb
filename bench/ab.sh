#!/usr/bin/env bash
# Two builds of metarender side by side on the same scenes (docs/benchmarks.md, "Before and
# after"): each scene rendered by the old and the new binary alternately ROUNDS times in one
# run; prints each render time, and the ratio of the fastest times (new / old: below 1 is
# faster). Both binaries must produce the same scenes' images; the script also counts how many
# EXRs of the last round are byte-identical.
#
#   bench/ab.sh OLD_BINARY [NEW_BINARY] [ROUNDS] [-- RENDER ARGS…]
#   (default NEW_BINARY: target/release/metarender; ROUNDS: 3)
set -euo pipefail
cd "$(dirname "$0")/.."
old=$1
new=${2:-target/release/metarender}
rounds=${3:-3}
shift $(($# < 3 ? $# : 3))
[ "${1:-}" = "--" ] && shift
dir=out/bench-ab
mkdir -p "$dir"

# The physical figure-7 cloak (scenes/killeroo-cloak.toml without `interface = "none"`).
grep -v '^interface = "none"' scenes/killeroo-cloak.toml >"$dir/cloak-physical.toml"
for s in killeroo killeroo-cloak killeroo-linear killeroo-luneburg; do
    cp "scenes/$s.toml" "$dir/$s.toml"
done
cp scenes/killeroo.obj "$dir/"

# shellcheck source=bench/common.sh
. bench/common.sh

same=0 scenes=0
for s in killeroo cloak-physical killeroo-cloak killeroo-linear killeroo-luneburg; do
    best_a=1e9 best_b=1e9
    for _ in $(seq "$rounds"); do
        a=$(render_secs "$old" "$dir/$s.toml" "$dir/$s-old.exr" "$@")
        b=$(render_secs "$new" "$dir/$s.toml" "$dir/$s-new.exr" "$@")
        echo "  $s: old $a s, new $b s"
        best_a=$(min "$a" "$best_a")
        best_b=$(min "$b" "$best_b")
    done
    awk -v n="$s" -v a="$best_a" -v b="$best_b" \
        'BEGIN { printf "%s: fastest old %.3f s, new %.3f s: new/old %.3f\n", n, a, b, b / a }'
    scenes=$((scenes + 1))
    cmp -s "$dir/$s-old.exr" "$dir/$s-new.exr" && same=$((same + 1))
done
echo "$same of $scenes EXRs identical between the two binaries"
