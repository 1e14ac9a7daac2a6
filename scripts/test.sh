#!/usr/bin/env bash
# The README's second command: set up, build with -Werror, run every test (GoogleTest via ctest).
# GL tests need a headless context; TERRELL_REQUIRE_GL=1 turns "no context" from a skip into a
# failure (CI sets it). The conformance corpus is ../shared/scenes or TERRELL_SCENES_DIR.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
echo "test: step 1/4: packages (scripts/setup.sh)"
./scripts/setup.sh
echo "test: step 2/4: building everything (scripts/build.sh)"
./scripts/build.sh
# The layering, from the compiler's dependency output: no GL header outside
# renderer/{gl,context,pipeline}, and each folder includes only the layers below it.
echo "test: step 3/4: the layering (scripts/check_layers.py)"
python3 scripts/check_layers.py build
echo "test: step 4/4: the tests (ctest, 2 at a time; $((SECONDS - start)) s so far)"
ctest --test-dir build --output-on-failure --parallel 2 --timeout 900
echo "test: done in $((SECONDS - start)) s"
