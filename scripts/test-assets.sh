#!/usr/bin/env bash
# Third-party test assets: Debian's `assimp-testmodels` (the Open Asset Import Library's test
# models, 5.2.5 on Debian 12), unpacked into .deps/assimp-testmodels of this checkout. The OBJ and
# MTL files end up under .deps/assimp-testmodels/usr/share/assimp/models/ (OBJ/, invalid/, …);
# meshio/tests/assimp.rs reads every `.obj` below .deps/assimp-testmodels.
#
# The package is fetched with `apt-get download` (no root needed) from the sources this machine's
# apt already uses; when apt has no package lists yet, they are updated once (as root directly,
# otherwise through sudo, as scripts/setup.sh does). Idempotent and quiet when already done.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
dest="$root/.deps/assimp-testmodels"

say() { printf 'test-assets: %s\n' "$*" >&2; }
die() { printf 'test-assets: error: %s\n' "$*" >&2; exit 2; }

[ -f "$dest/.complete" ] && exit 0

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

download() { (cd "$work" && apt-get download -qq assimp-testmodels >/dev/null 2>&1); }

if ! download; then
  # Most likely no package lists yet: update them once, as setup.sh would.
  if [ "$(id -u)" -eq 0 ]; then sudo=(); else
    command -v sudo >/dev/null || die "apt-get download assimp-testmodels failed, and not root and no sudo to run apt-get update"
    sudo=(sudo)
  fi
  say "apt-get update"
  "${sudo[@]}" apt-get update -qq || die "apt-get update failed"
  download || die "apt-get download assimp-testmodels failed (is the package in this distribution's apt sources?)"
fi

say "unpacking assimp-testmodels into $dest"
rm -rf "$dest"
mkdir -p "$dest"
dpkg-deb -x "$work"/assimp-testmodels_*.deb "$dest"
compgen -G "$dest/usr/share/assimp/models/OBJ/*.obj" >/dev/null ||
  die "the package has no usr/share/assimp/models/OBJ/*.obj"
touch "$dest/.complete"
