#!/usr/bin/env bash
# Builds Terrell with AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/ (clang;
# scripts/sanitized-tree.sh) and runs the
# unit, service, batch and GL tests under them, plus a subset of the end-to-end tests
# (TERRELL_SANITIZE_E2E: a GoogleTest filter; "all" runs every e2e suite, "none" skips them).
# Leaks are errors (tests/sanitizers/lsan.supp lists the few third-party ones and why); any
# ASan or UBSan report fails the test. Runs in CI (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/sanitized-tree.sh
# The program, the test executables and their ctest suite lists (not the benchmark or the
# measurement tools), and the fuzz targets, which share the tree (scripts/fuzz.sh runs them).
# The e2e tests drive the program from outside: the plain tree's run against the sanitized
# program (tests/e2e/terrell_binary.h), so build/ has them (after scripts/test.sh, nothing to do).
tests=(terrell_unit_tests terrell_batch_tests terrell_service_tests terrell_gl_tests)
cmake --build build-asan --parallel "$(nproc)" --target terrell "${tests[@]}" \
  "${tests[@]/%/_suites}" fuzz_gltf fuzz_request fuzz_image
./scripts/build.sh terrell_e2e_tests > /dev/null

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

# ctest runs one test per GoogleTest suite (tests/cmake/gtest_suites.cmake): the unit,
# service, batch and GL suites, but the GL tests scripts/sanitized-tree.sh names.
ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" --timeout 900 \
  -E '^Viewer\.'

# The e2e tests against the sanitized program: those that start no shared server (the CLI,
# HTTP semantics, tokens) and a subset of the server suites (TERRELL_SANITIZE_E2E: a GoogleTest
# filter of more; "all": every e2e test; "none": no more). The program inherits the sanitizer
# options; a report makes it exit non-zero, which the tests' exit-code and terminate() checks
# catch.
export TERRELL_TEST_BINARY="$PWD/build-asan/service/terrell"
clients='Cli.*:HttpSemantics.*:HttpKeepAlive.*:HttpKeepAliveAttack.*:Auth.*:AuthStart.*'
e2e="${TERRELL_SANITIZE_E2E:-ServerTest.HealthReady*:ServerTest.EveryError*:ServerTest.BodyOver*:ServerTest.ScenesAre*:ReliabilityInput.*:ReliabilityClients.*:AttackParsing.*:AttackSignals.*:AttackConnections.PerClient*}"
case "$e2e" in
  all) filter='*' ;;
  none) filter="$clients" ;;
  *) filter="$clients:$e2e" ;;
esac
./build/tests/e2e/terrell_e2e_tests --gtest_filter="$filter"
echo "sanitize: ASan+UBSan suites passed"
