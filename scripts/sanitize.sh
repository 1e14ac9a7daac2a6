#!/usr/bin/env bash
# Builds Terrell with AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/ and runs the
# unit, service, batch and GL tests under them, plus a subset of the end-to-end tests
# (TERRELL_SANITIZE_E2E: a ctest -R regex; "all" runs every e2e test, "none" skips them).
# Leaks are errors except inside Mesa/LLVM/OIIO (tests/sanitizers/lsan.supp says why);
# any UBSan report stops the test.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
flags="-fsanitize=address,undefined -fno-omit-frame-pointer"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTERRELL_WERROR=ON \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build build-asan --parallel "$(nproc)"

supp="$PWD/tests/sanitizers/lsan.supp"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=$supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"

# Unit, service, batch and GL suites: every test that does not start a server.
e2e_suites='^(ServerTest|CorpusServerTest|Shards|Reliability[A-Za-z]*)\.'
ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" --timeout 900 -E "$e2e_suites"

e2e="${TERRELL_SANITIZE_E2E:-ServerTest\.(HealthReady|EveryError|BodyOver|ScenesAre)|Reliability(Test|Input)\.}"
if [ "$e2e" != "none" ]; then
  [ "$e2e" = "all" ] && e2e="$e2e_suites"
  # The server children inherit the sanitizer options; a report there makes the server exit
  # non-zero, which the fixture's terminate() check catches.
  ctest --test-dir build-asan --output-on-failure --timeout 900 -R "$e2e"
fi
echo "sanitize: ASan+UBSan suites passed"
