#!/usr/bin/env bash
# The shared side-by-side benchmark (../shared/bench/side-by-side.sh: Penumbra's reference scene
# beside the floor renderer and Bevy, in alternating rounds), plus the case it lacks:
# reference_many (1000 spheres) beside Bevy's `many` case of the same layout, also in
# alternating rounds, with the median of the per-round ratios and its range.
# Usage, from the project root: bash scripts/side-by-side.sh [--rounds N] [--no-bevy]
# (--no-bevy skips the many case too: the floor has no such case). Run it on an idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
shared=../shared/bench
[ -x "$shared/side-by-side.sh" ] || { echo "side-by-side: $shared/side-by-side.sh not found" >&2; exit 1; }
rounds=3; bevy=1
args=("$@")
while [ $# -gt 0 ]; do
  case "$1" in
    --no-bevy) bevy=0;;
    --rounds) rounds=$2; shift;;
    *) echo "usage: scripts/side-by-side.sh [--rounds N] [--no-bevy]" >&2; exit 2;;
  esac; shift
done
bash "$shared/side-by-side.sh" "${args[@]}"
[ "$bevy" = 1 ] || exit 0
anchor=${XDG_CACHE_HOME:-$HOME/.cache}/penumbra-anchors/bevy-target/release/bevy_anchor
[ -x "$anchor" ] || { echo "side-by-side: $anchor is missing (the shared script builds it)" >&2; exit 1; }
pen=target/release/penumbra
log=$(mktemp)
for r in $(seq 1 "$rounds"); do
  p=$("$pen" bench examples/scenes/reference_many.scene.toml --frames 20 2>&1 \
      | grep -oE '^median: [0-9.]+' | cut -d' ' -f2)
  b=$("$anchor" many --warmup 10 --frames 20 2>/dev/null | grep -oE ' median=[0-9.]+' | head -1 | cut -d= -f2)
  echo "$p $b" >> "$log"
done
python3 - "$log" <<'PY'
import statistics, sys
rows = [[float(v) for v in line.split()] for line in open(sys.argv[1]) if len(line.split()) == 2]
if not rows:
    sys.exit("side-by-side: the many case produced no figures")
ratios = [p / b for p, b in rows]
print(f"reference_many (1000 spheres, 4 soft cascades), {len(rows)} rounds: "
      f"penumbra {statistics.median(r[0] for r in rows):.1f} ms | bevy {statistics.median(r[1] for r in rows):.1f} ms")
print(f"ratio many/bevy {statistics.median(ratios):.3f}x (range {min(ratios):.3f}-{max(ratios):.3f})")
PY
rm -f "$log"
