#!/usr/bin/env bash
# Runs the whole test suite, CPU and GPU tests, then the editor's browser tests. GPU tests run on
# whatever adapter wgpu finds; without a GPU that is Mesa's lavapipe, which scripts/setup.sh
# installs (with Debian's chromium for the capture page and the editor tests).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh chromium "$@"
[ -f "$HOME/.cargo/env" ] && . "$HOME/.cargo/env"
# Tests never write to the user's variant cache (each test also points its own at a temp folder).
export PENUMBRA_CACHE_DIR="${PENUMBRA_CACHE_DIR:-$(mktemp -d)/penumbra-cache}"
# Two test threads: the GPU tests share the machine's cores with the software rasterizer.
cargo test --workspace -- --test-threads=2
# Lints, warnings as errors; among them the library crates' ban on unwrap, expect and panic
# outside tests (docs/reliability.md, "Panics"). rustup's minimal profile has no clippy.
cargo clippy --version >/dev/null 2>&1 || rustup component add clippy
cargo clippy --workspace --all-targets -- -D warnings
# The editor's page: built with Node.js, tested in chromium against the real server.
bash scripts/editor-page.sh
cargo build -p penumbra
(cd editor && npm test)
