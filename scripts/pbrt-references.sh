#!/usr/bin/env bash
# Renders pbrt-v4's own images of the test data's pbrt-v4 scenes: the independent references
# that tests/it/pbrt_reference.rs compares metarender's imports against.
#
#   PBRT=/path/to/pbrt bash scripts/pbrt-references.sh [--res N] [--spp N]
#
# PBRT is a pbrt-v4 binary (https://github.com/mmp/pbrt-v4, built as its README says:
# `git clone --recursive`, `cmake -DCMAKE_BUILD_TYPE=Release`, `make pbrt_exe`). The
# references in tests/data/pbrt-references/ were made with commit 5f7a6068; README.md there
# says how that binary was built.
#
# Each scene is rendered as it is in the test data, with three changes made to a copy, and
# nothing else:
#   - Film resolution N×N (default 128), Sampler "zsobol" with the given samples per pixel
#     (default 1024), and PixelFilter "box" (radius ½ pixel: metarender's film filter): the
#     test renders the import at the same resolution;
#   - the files the test data does not carry are replaced by what metarender's importer reads
#     in their place, with its warning: a missing imagemap is grey 0.5 × its scale (a
#     "constant" texture of 0.5 here) and the missing spds/Au.*.spd files are pbrt-v4's own
#     named spectra metal-Au-eta and metal-Au-k (the same measured data).
# The output is one linear sRGB EXR per scene, tests/data/pbrt-references/NAME.exr.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

die() { printf 'pbrt-references.sh: error: %s\n' "$*" >&2; exit 2; }

res=128 spp=1024
while [ $# -gt 0 ]; do
    case $1 in
    --res) res=$2 && shift 2 ;;
    --spp) spp=$2 && shift 2 ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' && exit 0 ;;
    *) die "unknown option $1 (see --help)" ;;
    esac
done
[ -n "${PBRT:-}" ] && [ -x "$PBRT" ] || die "set PBRT to a pbrt-v4 binary (see --help)"

out=$root/tests/data/pbrt-references
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# render SOURCE.pbrt NAME: a copy of SOURCE beside its folder's files, changed as above.
render() {
    local src=$1 name=$2 dir
    dir=$work/$name
    mkdir -p "$dir"
    cp -a "$(dirname "$src")/." "$dir/"
    perl -0pi -e '
        s/"integer (x|y)resolution"\s*\[?\s*\d+\s*\]?/"integer $1resolution" [ '"$res"' ]/g;
        s/Sampler\s+"\w+"(\s*"integer pixelsamples"\s*\[?\s*\d+\s*\]?)?/Sampler "zsobol" "integer pixelsamples" [ '"$spp"' ]/;
        s/"string filename"\s*\[?\s*"textures\/lines\.png"\s*\]?/"rgb value" [ 0.5 0.5 0.5 ]/;
        s/(Texture\s+"grid"\s+"spectrum"\s+)"imagemap"/$1"constant"/;
        s/"spds\/Au\.(eta|k)\.spd"/"metal-Au-$1"/g;
        s/^WorldBegin/PixelFilter "box"\nWorldBegin/m;
    ' "$dir/$(basename "$src")"
    printf 'pbrt-references.sh: %s (%sx%s, %s spp)\n' "$name" "$res" "$res" "$spp" >&2
    (cd "$dir" && "$PBRT" --nthreads 2 --outfile "$out/$name.exr" "$(basename "$src")" >/dev/null)
}

mkdir -p "$out"
render tests/data/pbrt-killeroos/killeroo-simple.pbrt killeroo-simple
render tests/data/pbrt-killeroos/killeroo-gold.pbrt killeroo-gold
render tests/data/pbrt-killeroos/killeroo-coated-gold.pbrt killeroo-coated-gold
render tests/data/pbrt/imagemap/imagemap.pbrt imagemap
ls -l "$out"/*.exr >&2
