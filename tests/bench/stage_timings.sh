#!/usr/bin/env bash
# Per-stage timings of the box room (medians of frames 2..N through `terrell render --repeat`),
# as a markdown table. Usage: tests/bench/stage_timings.sh [N]
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=./build/service/terrell
n=${1:-9}
echo "| output | beta (toward far wall) | faces | faces_render | faces_transfer | sphere | readback | encode | total | fps (to readback) |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for size in 512 1024; do
  for beta in 0 0.9; do
    for faces in auto paper; do
      extra=()
      label="per-face 1/D sizes, adaptive sphere"
      if [ "$faces" = paper ]; then extra=(--face-size "$size" --tessellation 32); label="6 x ${size}², 32x32 cells"; fi
      json=$($bin render --width "$size" --height "$size" --velocity "0,0,-$beta" --repeat "$n" --timings --out /tmp/terrell-bench.png "${extra[@]}")
      python3 - "$size" "$beta" "$label" "$json" <<'PY'
import json, sys
size, beta, label, t = sys.argv[1], sys.argv[2], sys.argv[3], json.loads(sys.argv[4])
render = t["faces_render"] + t["faces_transfer"] + t["sphere"] + t["readback"]
print(f"| {size}² | {beta} | {label} | {t['faces_render']:.1f} | {t['faces_transfer']:.1f} | {t['sphere']:.1f} | {t['readback']:.1f} | {t['encode']:.1f} | {t['total']:.1f} | {1000/render:.1f} |")
PY
    done
  done
done
