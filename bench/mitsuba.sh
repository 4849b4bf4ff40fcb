#!/usr/bin/env bash
# metarender against Mitsuba 3.9.1 on the matched scenes of issue 11, in one run:
# samples/s of each renderer (interleaved rounds), and the equal-time error against each
# renderer's own converged reference. Writes the Markdown tables to .bench/mitsuba-results.md
# and prints them at the end.
#
#   bash bench/mitsuba.sh [--mesh killeroo|dragon|both] [--quick]
#
#   --mesh   which scene (default both; the dragon only when shared/data/stanford-dragon.obj
#            exists beside the repository, otherwise it is skipped with a message)
#   --quick  128² instead of 512², references at 256 spp instead of 4,096, one round instead
#            of three: a check that everything works (a few minutes)
#
# Everything it needs is set up here, idempotently, under .bench/ (git-ignored):
#   .bench/venv   Python venv with mitsuba==3.9.1 and numpy from PyPI;
#   .bench/llvm   Debian's libllvm19 unpacked (apt-get download + dpkg-deb -x, nothing installed):
#                 Mitsuba's llvm_ad_rgb needs an LLVM newer than Debian 12's 14, which aborts;
#   .bench/refs   the references, keyed by a hash of scene, mesh, sample count and renderer, so
#                 a rerun skips them;
# and metarender is built in release (Embree 4 from $EMBREE_DIR, this checkout's .deps/embree4,
# the main worktree's, or scripts/setup.sh).
#
# The full run takes roughly 20-30 minutes per scene on 2 cores, most of it the 4,096-spp
# references (cached afterwards). The machine should be quiet: the uptime before and after is
# recorded with the results.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
cmdline="bash bench/mitsuba.sh $*"

say() { printf 'mitsuba.sh: %s\n' "$*" >&2; }
die() { printf 'mitsuba.sh: error: %s\n' "$*" >&2; exit 2; }

# --- options -----------------------------------------------------------------------------------
meshes=(killeroo dragon)
quick=0
while [ $# -gt 0 ]; do
    case $1 in
    --mesh)
        [ $# -ge 2 ] || die "--mesh needs killeroo, dragon or both"
        case $2 in
        killeroo | dragon) meshes=("$2") ;;
        both) meshes=(killeroo dragon) ;;
        *) die "--mesh $2: expected killeroo, dragon or both" ;;
        esac
        shift 2
        ;;
    --quick) quick=1 && shift ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' && exit 0 ;;
    *) die "unknown option $1 (see --help)" ;;
    esac
done
if [ "$quick" -eq 1 ]; then
    res=128 ref_spp=256 rounds=1
else
    res=512 ref_spp=4096 rounds=3
fi
threads=2
bench=$root/.bench
mkdir -p "$bench"

# --- 1. setup ----------------------------------------------------------------------------------
apt_updated=0
apt_update_once() {
    [ "$apt_updated" -eq 1 ] && return 0
    say "apt-get update"
    apt-get update -qq
    apt_updated=1
}

# The venv with Mitsuba 3.9.1 and numpy (python3-venv installed first if the venv module is
# missing, as on a bare Debian 12).
venv=$bench/venv
py=$venv/bin/python
venv_ok() {
    [ -x "$py" ] && "$py" -c 'import importlib.metadata as m, numpy
assert m.version("mitsuba") == "3.9.1"' 2>/dev/null
}
if ! venv_ok; then
    if ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
        apt_update_once
        apt-get install -y -qq python3-venv
    fi
    [ -x "$py" ] || python3 -m venv "$venv"
    say "pip install mitsuba==3.9.1 numpy"
    "$py" -m pip install -q mitsuba==3.9.1 numpy
    venv_ok || die "$venv: mitsuba 3.9.1 and numpy still not importable"
fi

# libllvm19 unpacked for Dr.Jit's LLVM back-end.
llvm_lib() { find "$bench/llvm" -name 'libLLVM.so.19.1' -print -quit 2>/dev/null; }
if [ -z "$(llvm_lib)" ]; then
    say "apt-get download libllvm19"
    rm -f "$bench"/libllvm19_*.deb
    (cd "$bench" && apt-get download libllvm19 2>/dev/null) ||
        { apt_update_once && (cd "$bench" && apt-get download libllvm19); }
    mkdir -p "$bench/llvm"
    dpkg-deb -x "$bench"/libllvm19_*.deb "$bench/llvm"
    [ -n "$(llvm_lib)" ] || die "libllvm19 has no libLLVM.so.19.1"
fi
export DRJIT_LIBLLVM_PATH
DRJIT_LIBLLVM_PATH=$(llvm_lib)

# metarender in release. Embree 4: $EMBREE_DIR if set, this checkout's .deps/embree4, the main
# worktree's (a git worktree shares it), else scripts/setup.sh makes one.
if [ -z "${EMBREE_DIR:-}" ] && [ ! -d .deps/embree4 ]; then
    main_tree=$(dirname "$(git rev-parse --path-format=absolute --git-common-dir 2>/dev/null || echo .)")
    if [ -d "$main_tree/.deps/embree4" ]; then
        export EMBREE_DIR=$main_tree/.deps/embree4
    else
        bash scripts/setup.sh
    fi
fi
say "cargo build --release"
cargo build --release --quiet
bin=$root/target/release/metarender

# --- 2-4. the scenes, samples/s, equal-time error (bench/mitsuba_scene.py) ----------------------
load_before=$(uptime)
sections=()
for mesh in "${meshes[@]}"; do
    say "$mesh: ${res}², $rounds round(s), references at $ref_spp spp"
    sections+=("$("$py" bench/mitsuba_scene.py bench "$bench/scenes" --mesh "$mesh" --bin "$bin" \
        --res "$res" --rounds "$rounds" --ref-spp "$ref_spp" --threads "$threads")")
done
load_after=$(uptime)

# --- 5. the results ----------------------------------------------------------------------------
commit=$(git rev-parse --short HEAD)
git diff --quiet HEAD -- src ffi media expr meshio Cargo.toml Cargo.lock 2>/dev/null || commit="$commit (with uncommitted changes)"
results=$bench/mitsuba-results.md
{
    echo "## metarender against Mitsuba 3.9.1 (issue 11)"
    echo
    echo "- command: \`$cmdline\`"
    echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'); metarender $commit; Mitsuba 3.9.1, LLVM $(basename "$DRJIT_LIBLLVM_PATH")"
    echo "- machine: $(nproc) cores, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1); $threads threads for every renderer"
    echo "- load before: \`${load_before# }\`"
    echo "- load after: \`${load_after# }\`"
    echo
    printf '%s\n\n' "${sections[@]}"
} >"$results"
echo
cat "$results"
say "written to ${results#"$root"/}"
