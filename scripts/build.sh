#!/usr/bin/env bash
# Configures and builds Terrell into build/ (-O2 with line tables, -g1: enough for backtraces and
# perf; full -g made the build a third slower; warnings as errors).
# Usage: scripts/build.sh [TARGET...]   (no target: everything, the tests included)
# Progress: one line per compile step, "build [done/total, percent, seconds] what".
set -euo pipefail
cd "$(dirname "$0")/.."
echo "build: configuring build/ (cmake)"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTERRELL_WERROR=ON \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" >/dev/null
target_args=()
for t in "$@"; do target_args+=(--target "$t"); done
echo "build: compiling ${*:-everything} on $(nproc) cores"
NINJA_STATUS="build [%f/%t, %p, %es] " cmake --build build --parallel "$(nproc)" "${target_args[@]}"
