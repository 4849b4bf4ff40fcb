#!/usr/bin/env bash
# The times that tests used to assert (issue 21: "ten tests assert wall-clock limits"), measured
# here instead; the tests keep what the behaviour is (refused before reading, clamped, found at
# its line). docs/benchmarks.md has the numbers.
# Usage: bash benches/ingest-timing.sh (from the repository root, after a release build;
# METARENDER names another binary; METARENDER_DRAGON_PLY the dragon's PLY, if at hand).
set -euo pipefail
bin=$(realpath "${METARENDER:-target/release/metarender}")
# The shared meshes: METARENDER_SHARED_DATA, else the first shared/data above the checkout (as
# metarender_meshio::generate::shared_data looks for them).
data=${METARENDER_SHARED_DATA:-}
for up in .. ../.. ../../..; do
    if [[ -z "$data" && -d "$up/shared/data" ]]; then data=$(realpath "$up/shared/data"); fi
done
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"

# Seconds of wall-clock time of a command (its output discarded, its exit status ignored).
seconds() {
    local start end
    start=$(date +%s.%N)
    "$@" >/dev/null 2>&1 || true
    end=$(date +%s.%N)
    echo "$end - $start" | bc
}

# A scene of render settings $1, the triangle tri.obj and extra tables $2, as s.toml.
scene() {
    printf 'v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n' >tri.obj
    printf '[render]\n%b\n\n[camera]\neye = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 60.0\n\n[[lights]]\ntype = "point"\nposition = [0.0, 0.0, 3.0]\nintensity = [9.0, 9.0, 9.0]\n\n[[objects]]\ntype = "mesh"\nfile = "%s"\n%b' \
        "$1" "${3:-tri.obj}" "${2:-}" >s.toml
}

echo "## refusals and clamps (tests/it/reliability.rs)"
scene 'width = 4000\nheight = 4000\nspp = 1024'
printf 'unwritable output, a 4000x4000x1024 scene: %.3f s\n' "$(seconds "$bin" render s.toml -o /nonexistent/o.exr)"
scene 'width = 100000\nheight = 100000\nspp = 1'
printf 'a 100000x100000 render refused from its estimate: %.3f s\n' "$(seconds "$bin" render s.toml -o o.exr)"
scene 'width = 32\nheight = 24\nspp = 2'
printf -- '--threads 10000, clamped, a 32x24x2 render: %.3f s\n' "$(seconds "$bin" render s.toml -o o.exr --threads 10000)"
scene 'width = 640\nheight = 480\nspp = 4'
printf 'the signal test'"'"'s render, 640x480x4 on 1 thread: %.3f s\n' "$(seconds "$bin" render s.toml -o o.exr --threads 1)"

echo "## many media (class 10 of issue 8; many_media_load_render_and_a_late_overlap_is_found)"
# n Luneburg lenses of radius 0.004 on a lattice of spacing 0.01, as the test builds them.
media() {
    awk -v n="$1" 'BEGIN {
        side = int(sqrt(n)); if (side * side < n) side++;
        for (i = 0; i < n; i++) {
            x = 0.01 * (i % side - side / 2); y = 0.01 * (int(i / side) - side / 2);
            printf "\n[[objects]]\ntype = \"medium\"\nname = \"lens %d\"\nmedium = \"luneburg\"\nradius = 0.004\ncenter = [%.4f, %.4f, 0.5]\n", i, x, y
        }
    }'
}
for n in 2000 20000; do
    scene 'width = 32\nheight = 24\nspp = 2' "$(media "$n")"
    printf '%6d media, validate: %.3f s\n' "$n" "$(seconds "$bin" validate s.toml)"
done

echo "## a bad line deep in a large OBJ (meshio/tests/errors.rs, tests/it/scale.rs)"
# About 64 MB of triangles with a face naming a texture coordinate that does not exist, 80 % in.
awk 'BEGIN {
    blocks = int(64 * 1048576 / 64); bad = int(blocks * 0.8);
    for (b = 0; b < blocks; b++) {
        if (b == bad) print "f 1/1 2/1 3/1";
        printf "v 0.125 -1.5 2.25\nv 3.5 4.75 -5.125\nv 6.5 7.25 8.75\nf -3 -2 -1\n"
    }
}' >big.obj
scene 'width = 32\nheight = 24\nspp = 2' '' big.obj
mb=$(echo "$(stat -c %s big.obj) / 1000000" | bc -l)
t=$(seconds "$bin" validate s.toml)
printf '%.0f MB OBJ, validate to its bad line: %.3f s (%.0f MB/s)\n' "$mb" "$t" "$(echo "$mb / $t" | bc -l)"
rm big.obj

if [[ -f "$data/killeroo.obj" ]]; then
    echo "## Loop subdivision (meshio/tests/subdivide.rs)"
    cp "$data/killeroo.obj" k.obj
    scene 'width = 32\nheight = 24\nspp = 2' '' k.obj
    t0=$(seconds "$bin" validate s.toml)
    scene 'width = 32\nheight = 24\nspp = 2' 'subdivide = 1\n' k.obj
    t1=$(seconds "$bin" validate s.toml)
    printf 'killeroo, validate: %.3f s; with subdivide = 1 (33,264 triangles): %.3f s\n' "$t0" "$t1"
fi

if [[ -n "${METARENDER_DRAGON_PLY:-}" ]]; then
    echo "## the dragon's PLY (meshio/tests/ply.rs)"
    scene 'width = 32\nheight = 24\nspp = 2' '' "$METARENDER_DRAGON_PLY"
    printf 'dragon_vrip.ply, validate: %.3f s\n' "$(seconds "$bin" validate s.toml)"
fi
