#!/usr/bin/env bash
# Rewrites tests/golden/*.png from the current build. Look at every image before committing.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
TERRELL_UPDATE_GOLDENS=1 ./build/tests/gl/terrell_gl_tests --gtest_filter='*Golden*'
git status --short tests/golden
