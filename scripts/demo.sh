#!/usr/bin/env bash
# Renders the built-in demo scene to penumbra.png (and prints the adapter and time taken).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
[ -f "$HOME/.cargo/env" ] && . "$HOME/.cargo/env"
cargo run --release -p penumbra -- render --out "${1:-penumbra.png}"
