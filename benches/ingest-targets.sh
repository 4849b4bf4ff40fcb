#!/usr/bin/env bash
# Issue 23's targets, measured in one run (docs/benchmarks.md, "Ingestion at the machine's
# limit"): binary PLY and OBJ read rates (meshio's `parse_speed`), the 10.5M OBJ scene with
# default settings and the 100M binary PLY scene to the first 640×480 frame, with their peaks.
#
#   bash benches/ingest-targets.sh [ROUNDS] [DIR]
#
# From the repository root, after `cargo build --release --workspace --examples`. DIR (default
# /tmp/scale) holds the generated meshes (1.9 GB + 440 MB, made once by `meshgen`) and scenes.
# Every run is followed by the CPU time other processes took during it ("others", from
# /proc/stat less the run's own user + system time): these machines are shared, and a run
# whose "others" is more than a few per cent of its wall time × cores was not alone.
set -euo pipefail
rounds=${1:-3}
dir=${2:-/tmp/scale}
root=$(pwd)
bin=$root/target/release/metarender
speed=$root/target/release/examples/parse_speed
meshgen=$root/target/release/examples/meshgen
mkdir -p "$dir"
[[ -f $dir/d100M.ply ]] || "$meshgen" dragon 100M "$dir/d100M.ply"
[[ -f $dir/d10M.obj ]] || "$meshgen" dragon 10M "$dir/d10M.obj"
# No bvh key: the default (`auto`) flavour.
scripts/scale-scene.sh "$dir/d100M.ply" 115 0.2255 >"$dir/t100M.toml"
scripts/scale-scene.sh "$dir/d10M.obj" 12 0.2255 >"$dir/t10M.toml"

hz=$(getconf CLK_TCK)
# Busy CPU seconds of the whole machine so far (user, nice, system, irq, softirq, steal).
busy() { awk -v hz="$hz" '/^cpu /{ print ($2 + $3 + $4 + $7 + $8 + $9) / hz }' /proc/stat; }

# measure LABEL CMD...: runs CMD under /usr/bin/time and prints LABEL, the lines of CMD's
# output that hold the figures, the wall and CPU times, the peak and the others' CPU.
measure() {
    local label=$1 before after
    shift
    before=$(busy)
    /usr/bin/time -f 'TIME %e %U %S %M' "$@" >"$dir/out.log" 2>&1
    after=$(busy)
    awk -v label="$label" -v b="$before" -v a="$after" '
        /MB\/s/ { rate = $0 }
        /^stats:/ { match($0, /peak RSS [0-9.]+ B\/triangle/); peak = substr($0, RSTART + 9, RLENGTH - 9)
                    match($0, /loaded in [0-9.]+ s/); load = substr($0, RSTART + 10, RLENGTH - 10)
                    match($0, /BVH built in [0-9.]+ s/); build = substr($0, RSTART + 13, RLENGTH - 13) }
        /^TIME/ { wall = $2; cpu = $3 + $4
                  printf "%-10s wall %6.2f s  cpu %6.2f s  others %5.2f s", label, wall, cpu, a - b - cpu
                  if (rate != "") printf "  | %s", rate
                  if (peak != "") printf "  | load %s, build %s, peak %s", load, build, peak
                  printf "\n" }' "$dir/out.log"
}

for r in $(seq "$rounds"); do
    echo "# round $r, load average $(cut -d' ' -f1-3 /proc/loadavg)"
    measure ply "$speed" "$dir/d100M.ply" --alone
    measure obj "$speed" "$dir/d10M.obj" --alone
    measure 10.5M "$bin" render "$dir/t10M.toml" --stats -o "$dir/t10M.exr"
    measure 100M "$bin" render "$dir/t100M.toml" --stats -o "$dir/t100M.exr"
done
