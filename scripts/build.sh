#!/usr/bin/env bash
# Configures and builds Terrell into build/ (Release with debug info, warnings as errors).
# Usage: scripts/build.sh [TARGET...]   (no target: everything, the tests included)
# Progress: one line per compile step, "build [done/total, percent, seconds] what".
set -euo pipefail
cd "$(dirname "$0")/.."
echo "build: configuring build/ (cmake)"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTERRELL_WERROR=ON >/dev/null
target_args=()
for t in "$@"; do target_args+=(--target "$t"); done
echo "build: compiling ${*:-everything} on $(nproc) cores"
NINJA_STATUS="build [%f/%t, %p, %es] " cmake --build build --parallel "$(nproc)" "${target_args[@]}"
