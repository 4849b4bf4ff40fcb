#!/usr/bin/env bash
# One load, many renders (docs/benchmarks.md): the 100 frames of benches/batch-dragon.toml through
# one `metarender batch`, against 100 `metarender render` calls with the same camera each.
# Usage: bash benches/batch-reuse.sh [MANIFEST] (run from the repository root, after a release build).
set -euo pipefail
manifest=${1:-benches/batch-dragon.toml}
bin=${METARENDER:-target/release/metarender}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
scene=$(dirname "$manifest")/$(sed -n 's/^scene = "\(.*\)"/\1/p' "$manifest")

# The same jobs as single renders: each frame's overrides from the dry run.
"$bin" batch "$manifest" --dry-run 2>/dev/null >"$out/jobs.tsv"
start=$(date +%s.%N)
while IFS=$'\t' read -r -a fields; do
    index=${fields[0]}
    args=()
    for s in "${fields[@]:5}"; do args+=(--set "$s"); done
    "$bin" render "$scene" -o "$out/render-$index.exr" "${args[@]}" 2>/dev/null
done <"$out/jobs.tsv"
renders=$(echo "$(date +%s.%N) - $start" | bc)

rm -rf "$(dirname "$manifest")/../out/bench"
start=$(date +%s.%N)
"$bin" batch "$manifest" 2>/dev/null
batch=$(echo "$(date +%s.%N) - $start" | bc)
n=$(wc -l <"$out/jobs.tsv")
# The promise of docs/batch.md: the same settings give the same bytes, EXR and PNG.
same=0 same_png=0
for ((i = 0; i < n; i++)); do
    f=$(dirname "$manifest")/../out/bench/$(printf '%03d' "$i")
    cmp -s "$out/render-$i.exr" "$f.exr" && same=$((same + 1))
    cmp -s "$out/render-$i.png" "$f.png" && same_png=$((same_png + 1))
done
printf '%d frames: %d render calls %.1f s, one batch %.1f s, speed-up %.1fx; %d of %d EXRs identical, %d of %d PNGs\n' \
    "$n" "$n" "$renders" "$batch" "$(echo "$renders / $batch" | bc -l)" "$same" "$n" "$same_png" "$n"
