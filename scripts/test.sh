#!/usr/bin/env bash
# Runs the whole test suite, CPU and GPU tests. GPU tests run on whatever adapter wgpu finds;
# without a GPU that is Mesa's lavapipe, which scripts/setup.sh installs.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh chromium "$@"
[ -f "$HOME/.cargo/env" ] && . "$HOME/.cargo/env"
# Two test threads: the GPU tests share the machine's cores with the software rasterizer.
cargo test --workspace -- --test-threads=2
