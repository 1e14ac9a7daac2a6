#!/usr/bin/env bash
# Single-frame latency of the same request through HTTP (curl against `terrell serve`, one
# worker, sequential) and in the CLI (`terrell render --repeat`), side by side in one run.
# Prints medians in ms. Usage: [TERRELL_BIN=…] tests/bench/http_vs_cli.sh [N] [SIZE] [BETA]
set -euo pipefail
cd "$(dirname "$0")/../.."
n=${1:-15}
size=${2:-512}
beta=${3:-0.9}
bin=${TERRELL_BIN:-./build/service/terrell}
data=$(mktemp -d)
$bin serve --host 127.0.0.1 --port 0 --workers 1 --data-dir "$data" > "$data/log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true; rm -rf "$data"' EXIT
port=""
for _ in $(seq 1 200); do
  port=$(sed -n 's/.*listening on [^:]*:\([0-9]*\).*/\1/p' "$data/log" | head -1)
  [ -n "$port" ] && curl -sf "127.0.0.1:$port/readyz" > /dev/null && break
  sleep 0.1
done
body="{\"observer\":{\"velocity\":[0,0,-$beta]},\"image\":{\"width\":$size,\"height\":$size}}"
median() { sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
curl -s -o /dev/null -X POST -H 'Content-Type: application/json' -d "$body" "127.0.0.1:$port/v1/render"  # warm-up
http=$(for _ in $(seq 1 "$n"); do
  curl -s -o /dev/null -w '%{time_total}\n' -X POST -H 'Content-Type: application/json' -d "$body" "127.0.0.1:$port/v1/render"
done | awk '{print $1 * 1000}' | median)
cli_json=$($bin render --width "$size" --height "$size" --velocity "0,0,-$beta" --repeat "$((n + 1))" --timings --out "$data/f.png")
cli=$(python3 -c "import json,sys; print(json.loads(sys.argv[1])['total'])" "$cli_json")
echo "| ${size}² β=$beta | HTTP (curl, end to end) | CLI (render+encode, in process) | HTTP / CLI |"
echo "|---|---|---|---|"
python3 -c "import sys; h,c=float(sys.argv[1]),float(sys.argv[2]); print(f'| median of {sys.argv[3]} | {h:.1f} ms | {c:.1f} ms | {h/c:.3f} |')" "$http" "$cli" "$n"
