#!/usr/bin/env bash
# The README's first command: set up, build, and start the HTTP service on port 8080 with the
# built-in box room as the default scene. Then, from another shell:
#   curl -X POST localhost:8080/v1/render -d '{}' -o frame.png
# Extra arguments go to `terrell serve` (e.g. --port 9000 --workers 2). SIGTERM/Ctrl-C drains
# the requests in flight and exits 0.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
exec ./build/service/terrell serve --port "${TERRELL_PORT:-8080}" "$@"
