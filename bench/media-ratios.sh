#!/usr/bin/env bash
# The cost of a medium in a rendered image (docs/benchmarks.md, "Rendering through a cloak"):
# each media scene against the same scene with the medium (and what it hides) removed,
# rendered alternately ROUNDS times in one run; prints each render time, and the ratio of
# the fastest times of each pair.
#
#   bench/media-ratios.sh [BINARY] [ROUNDS]     (default: target/release/metarender, 3)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/metarender}
rounds=${2:-3}
dir=out/bench-media
mkdir -p "$dir"

# The physical figure-7 cloak: scenes/killeroo-cloak.toml without `interface = "none"`.
grep -v '^interface = "none"' scenes/killeroo-cloak.toml >"$dir/cloak.toml"
# ... and without cloak and hidden ball (what a perfect cloak shows).
sed '/^# The hidden sphere/,$d' scenes/killeroo-cloak.toml >"$dir/no-cloak.toml"
# The Luneburg lens, and the same scene with the lens removed.
cp scenes/killeroo-luneburg.toml "$dir/luneburg.toml"
sed '/^\[\[objects\]\]$/{N;/medium/Q}' scenes/killeroo-luneburg.toml >"$dir/no-lens.toml"
cp scenes/killeroo.obj "$dir/"

# shellcheck source=bench/common.sh
. bench/common.sh
secs() { # the render time of a scene, written beside it
    render_secs "$bin" "$1" "$dir/$(basename "$1" .toml).exr" "${@:2}"
}

pair() { # name, scene, reference scene, extra args
    local best_a=1e9 best_b=1e9 a b
    for _ in $(seq "$rounds"); do
        a=$(secs "$2" "${@:4}")
        b=$(secs "$3" "${@:4}")
        echo "  $1: $a s, without: $b s"
        best_a=$(min "$a" "$best_a")
        best_b=$(min "$b" "$best_b")
    done
    awk -v n="$1" -v a="$best_a" -v b="$best_b" \
        'BEGIN { printf "%s: fastest %.3f s vs %.3f s without: ratio %.2f\n", n, a, b, a / b }'
}

pair "physical cloak (transformed-sdf)" "$dir/cloak.toml" "$dir/no-cloak.toml" "${@:3}"
pair "luneburg lens" "$dir/luneburg.toml" "$dir/no-lens.toml" "${@:3}"
