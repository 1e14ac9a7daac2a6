#!/usr/bin/env bash
# The README's second command: set up, build with -Werror, run every test (GoogleTest via ctest).
# GL tests need a headless context; TERRELL_REQUIRE_GL=1 turns "no context" from a skip into a
# failure (CI sets it). The conformance corpus is ../shared/scenes or TERRELL_SCENES_DIR.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
# The layering, from the compiler's dependency output: no GL header outside
# renderer/{gl,context,pipeline}, and each folder includes only the layers below it.
python3 scripts/check_layers.py build
ctest --test-dir build --output-on-failure --parallel 2 --timeout 900
