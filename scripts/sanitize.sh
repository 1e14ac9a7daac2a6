#!/usr/bin/env bash
# Builds Terrell with AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/ and runs the
# unit, service, batch and GL tests under them, plus a subset of the end-to-end tests
# (TERRELL_SANITIZE_E2E: a ctest -R regex; "all" runs every e2e test, "none" skips them).
# Leaks are errors (tests/sanitizers/lsan.supp lists the few third-party ones and why); any
# ASan or UBSan report fails the test. Runs in CI (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
# -O1 -g1: the optimisation level ASan's documentation suggests, and line tables for the
# reports (-O2 -g with both sanitizers compiled the request reader, then one 1,150-line file, in
# 46 s here, -O1 -g1 in 17 s). NDEBUG as in RelWithDebInfo, so the checks run over the code CI builds.
flags="-fsanitize=address,undefined -fno-omit-frame-pointer"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTERRELL_WERROR=ON \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
# The program and the test executables only (not the benchmark or the measurement tools).
cmake --build build-asan --parallel "$(nproc)" --target terrell terrell_unit_tests \
  terrell_batch_tests terrell_service_tests terrell_gl_tests terrell_e2e_tests

supp="$PWD/tests/sanitizers/lsan.supp"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=$supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
# Mesa's DRI driver (one file for every gallium driver, llvmpipe included) keeps a few blocks
# that only its own globals point to; eglTerminate dlcloses it, its globals vanish, and LSan
# reports those blocks from "<unknown module>" frames that no suppression can name. Loaded up
# front, the driver stays mapped until exit and the blocks stay reachable: no suppression
# needed, and everything else is still checked. (ASan wants to be first in the library list;
# the driver defines no allocator, so the order does not matter here.)
dri="/usr/lib/$(gcc -dumpmachine)/dri/swrast_dri.so"
if [ -f "$dri" ]; then
  export LD_PRELOAD="$dri${LD_PRELOAD:+:$LD_PRELOAD}"
  ASAN_OPTIONS="$ASAN_OPTIONS:verify_asan_link_order=0"
fi

# Unit, service, batch and GL suites: every test that does not start a server.
e2e_suites='^(ServerTest|CorpusServerTest|Shards|Reliability[A-Za-z]*|Attack[A-Za-z]*)\.'
ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" --timeout 900 -E "$e2e_suites"

e2e="${TERRELL_SANITIZE_E2E:-ServerTest\.(HealthReady|EveryError|BodyOver|ScenesAre)|Reliability(Input|Clients)\.|Attack(Parsing|Signals)\.|AttackConnections\.PerClient}"
if [ "$e2e" != "none" ]; then
  [ "$e2e" = "all" ] && e2e="$e2e_suites"
  # The server children inherit the sanitizer options; a report there makes the server exit
  # non-zero, which the fixture's terminate() check catches.
  ctest --test-dir build-asan --output-on-failure --timeout 900 -R "$e2e"
fi
echo "sanitize: ASan+UBSan suites passed"
