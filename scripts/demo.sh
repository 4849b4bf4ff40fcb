#!/usr/bin/env bash
# The README's render command: set up (idempotent), build, and render the demo scene (the
# paper's figure 8: negative anisotropic refraction in front of the Killeroo) to out/demo.exr,
# with a PNG preview beside it. Another scene may be given as the first argument.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/setup.sh
# With Open Image Denoise in place (scripts/setup.sh), the build can `render --denoise`.
features=()
if [ -f .deps/oidn/.complete ] || [ -n "${OIDN_DIR:-}" ]; then features=(--features denoise); fi
cargo build --release --locked "${features[@]}"
mkdir -p out
./target/release/metarender render "${1:-scenes/killeroo-linear.toml}" -o out/demo.exr
