#!/usr/bin/env bash
# The test command of the README: format and lint checks, then every test of the workspace.
# Runs scripts/setup.sh first (a quick no-op once Embree 4 is in place).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked
