#!/usr/bin/env bash
# Builds the editor's page and the CLI, then runs `penumbra edit` (arguments pass through:
# bash scripts/editor.sh examples/graphs/cel).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/editor-page.sh
[ -f "$HOME/.cargo/env" ] && . "$HOME/.cargo/env"
cargo build --release -p penumbra
exec "${CARGO_TARGET_DIR:-target}/release/penumbra" edit "$@"
