#!/usr/bin/env bash
# Configures build-asan/: clang with AddressSanitizer + UndefinedBehaviorSanitizer (no recovery)
# and libFuzzer's coverage on every target (TERRELL_FUZZ=ON, top-level CMakeLists.txt), at
# -O1 -g1 (the optimisation level ASan's documentation suggests, and line tables for reports).
# One tree serves both scripts/sanitize.sh (the test suites under the sanitizers) and
# scripts/fuzz.sh (the libFuzzer targets), so CI compiles the sanitized code once.
# Usage: scripts/sanitized-tree.sh   (then cmake --build build-asan --target ...)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang++ >/dev/null || ./scripts/setup.sh
# Left out of the sanitized test runs: four GL tests that compare whole frames at many sizes
# against references (40-50 s each under ASan); their code paths (the atlas, the scene
# footprint, the sky cache) are taken by faster GL tests in the same run, and the plain suite
# (scripts/test.sh) runs them.
pictures="PipelineTest.FaceAtlasKeepsTheQualityOfWholeFaces:PipelineTest.SceneFootprintKeepsThePicture"
pictures="$pictures:PipelineTest.AtlasLookupCoversWideAndTallFrames"
pictures="$pictures:SkyReuseTest.SweepAndPanFramesAreAsCloseToTheReferenceAsFreshOnes"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTERRELL_WERROR=ON \
  -DTERRELL_FUZZ=ON -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DTERRELL_GTEST_EXCLUDE="$pictures" -DTERRELL_E2E_TESTS=OFF \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" >/dev/null
