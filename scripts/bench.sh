#!/usr/bin/env bash
# The benchmark matrix of docs/benchmarks.md: both reference scenes, shadows off, hard and each
# soft level, at 1 and 4 cascades, with per-pass GPU times and shaded samples per pixel.
# Usage: bash scripts/bench.sh [FRAMES]   (run on an otherwise idle machine)
set -euo pipefail
cd "$(dirname "$0")/.."
frames="${1:-30}"
cargo build --release -p penumbra >/dev/null
bin=target/release/penumbra
for scene in examples/scenes/reference.scene.toml examples/scenes/reference_many.scene.toml; do
  echo "## $scene"
  echo "shadows=off cascades=-: $($bin bench "$scene" --frames "$frames" --shadows off --stats 2>/dev/null | grep -E 'median|p95|samples per pixel' | tr '\n' ' ')"
  for cascades in 1 4; do
    for filter in hard low medium high; do
      echo "shadows=$filter cascades=$cascades: $($bin bench "$scene" --frames "$frames" --shadows "$filter" --cascades "$cascades" --stats 2>/dev/null | grep -E 'median|p95|shadow passes|samples per pixel' | tr '\n' ' ')"
    done
  done
done
