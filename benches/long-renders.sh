#!/usr/bin/env bash
# Issue 22's costs at 3840×2160: the merge of N shares (its time, peak memory and the bytes it
# reads) and one checkpoint write (its time and size), measured with /usr/bin/time on the
# release binary. The scene is trivial (a quad and a sphere, `direct`): the film state is per
# pixel, so neither cost depends on the scene, be it 100M triangles. docs/benchmarks.md has the
# numbers.
# Usage: bash benches/long-renders.sh [N…] (from the repository root, after a release build;
# METARENDER names another binary; default N: 2 4 8 16).
set -euo pipefail
bin=$(realpath "${METARENDER:-target/release/metarender}")
scene=$(realpath tests/data/quad-sphere.toml)
counts=("${@:-2 4 8 16}")
# shellcheck disable=SC2206
counts=(${counts[*]})
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
sed -e 's/^width = 16$/width = 3840/; s/^height = 12$/height = 2160/; s/^spp = 1$/spp = 16/' "$scene" >s.toml
# "wall s, peak kB" of a command, from GNU time.
measure() {
    /usr/bin/time -f '%e %M' -o t.txt "$@" >/dev/null 2>&1
    read -r wall kb <t.txt
    echo "$wall s, peak $((kb / 1024)) MiB"
}
echo "merge of N shares of a 3840×2160 frame at 16 spp (direct):"
for n in "${counts[@]}"; do
    rm -f frame.exr.share-*
    for ((i = 0; i < n; i++)); do "$bin" render s.toml -o frame.exr --passes "$i/$n" 2>/dev/null; done
    size=$(stat -c %s frame.exr.share-0-of-"$n")
    echo "  N=$n: share $((size / 1000000)) MB each, $((size * n / 1000000)) MB read; merge $(measure "$bin" merge frame.exr.share-*-of-"$n" -o merged.exr)"
done
echo "checkpoints: the same frame in 16 passes of 1 spp, with a checkpoint after every pass and without:"
rm -f frame.exr*
echo "  without: $(measure "$bin" render s.toml -o frame.exr --pass-spp 1)"
rm -f frame.exr*
echo "  --checkpoint 0s: $(measure "$bin" render s.toml -o frame.exr --pass-spp 1 --checkpoint 0s)"
rm -f frame.exr*
"$bin" render s.toml -o frame.exr --pass-spp 1 --checkpoint 0s --time-limit 1s 2>/dev/null
echo "  a checkpoint of this frame: $(($(stat -c %s frame.exr.checkpoint) / 1000000)) MB; (with - without) / 16 is the cost of one"
