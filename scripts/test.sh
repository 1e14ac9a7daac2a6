#!/usr/bin/env bash
# The README's second command: set up, build with -Werror, run every test (GoogleTest via ctest).
# GL tests need a headless context; TERRELL_REQUIRE_GL=1 turns "no context" from a skip into a
# failure (CI sets it). The conformance corpus is ../shared/scenes or TERRELL_SCENES_DIR.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
ctest --test-dir build --output-on-failure --parallel 2 --timeout 900
