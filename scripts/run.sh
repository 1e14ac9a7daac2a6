#!/usr/bin/env bash
# The README's first command: set up, build, and render the built-in box room at beta = 0.9
# toward its far wall into frame.png (the HTTP service replaces this step when it lands).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
./build/service/terrell render --out frame.png --timings "$@"
echo "run: wrote $(pwd)/frame.png"
