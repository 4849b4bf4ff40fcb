#!/usr/bin/env bash
# The test command of the README: format and lint checks, then every test of the workspace.
# Runs scripts/setup.sh first (a quick no-op once Embree 4 and the test assets are in place);
# setup.sh unpacks Debian's assimp-testmodels, so the tests that read them must find them.
# With Open Image Denoise in place (setup.sh's .deps/oidn, or an OIDN_DIR), the build has the
# feature `denoise`, and the denoiser's tests run for real.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/setup.sh
features=()
if [ -f .deps/oidn/.complete ] || [ -n "${OIDN_DIR:-}" ]; then features=(--features metarender/denoise); fi
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked "${features[@]}" -- -D warnings
METARENDER_REQUIRE_ASSETS=1 cargo test --workspace --locked "${features[@]}"
