#!/usr/bin/env bash
# Renders Blender Cycles' images of Khronos glTF samples from Debian's assimp-testmodels: the
# independent references that tests/it/gltf_reference.rs compares metarender's imports
# against (tests/data/gltf-references/README.md).
#
#   BPY_PYTHON=/path/to/python bash scripts/gltf-references.sh [--spp N]
#
# BPY_PYTHON is a Python 3.11 with Blender as a module (`python3 -m venv V &&
# V/bin/pip install "bpy==4.2.*"`); the samples are found as scripts/test-assets.sh installs
# them (.deps/assimp-testmodels). Each sample is rendered by scripts/gltf-reference.py at
# 128×128 under a white sky, from the camera that metarender's importer chooses for it (the
# translation's `[camera]`, written out below so that the references do not depend on it).
set -euo pipefail
cd "$(dirname "$0")/.."
die() { printf 'gltf-references.sh: error: %s\n' "$*" >&2; exit 2; }
spp=1024
while [ $# -gt 0 ]; do
    case $1 in
    --spp) spp=$2 && shift 2 ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' && exit 0 ;;
    *) die "unknown option $1 (see --help)" ;;
    esac
done
[ -n "${BPY_PYTHON:-}" ] && [ -x "$BPY_PYTHON" ] || die "set BPY_PYTHON (see --help)"
models=.deps/assimp-testmodels/usr/share/assimp/models/glTF2
[ -d "$models" ] || die "no $models: run scripts/test-assets.sh"
out=tests/data/gltf-references
mkdir -p "$out"
ref() {
    local name=$1 file=$2
    shift 2
    "$BPY_PYTHON" scripts/gltf-reference.py "$models/$file" "$out/$name.exr" --spp "$spp" "$@" >/dev/null
}
ref box-textured BoxTextured-glTF/BoxTextured.gltf \
    --eye 0 0 2.532089 --look-at 0 0 0 --fov 40
ref 2-cylinder-engine 2CylinderEngine-glTF-Binary/2CylinderEngine.glb \
    --eye 1005.9874 766.3171 953.3456 --look-at 1005.36273 765.8486 952.7209 --fov 18.010721
ls -l "$out"/*.exr >&2
