#!/usr/bin/env bash
# The README's render command: set up (idempotent), build, and render the demo scene to
# out/demo.exr with a PNG preview beside it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/setup.sh
cargo build --release --locked
mkdir -p out
./target/release/metarender render "${1:-scenes/demo.toml}" -o out/demo.exr
