#!/usr/bin/env bash
# The README's first command: set up, build the `terrell` program, and start the HTTP service on
# port 8080 with the built-in box room as the default scene. Then, from another shell:
#   curl -X POST localhost:8080/v1/render -d '{}' -o frame.png
# Extra arguments go to `terrell serve` (e.g. --port 9000 --workers 2). SIGTERM/Ctrl-C drains
# the requests in flight and exits 0. Only the program is built here; scripts/test.sh builds
# the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
echo "run: step 1/3: packages (scripts/setup.sh)"
./scripts/setup.sh
echo "run: step 2/3: building terrell (scripts/build.sh terrell)"
./scripts/build.sh terrell
echo "run: step 3/3: serving on port ${TERRELL_PORT:-8080} ($((SECONDS - start)) s after start;" \
  "ready once /readyz answers 200)"
exec ./build/service/terrell serve --port "${TERRELL_PORT:-8080}" "$@"
