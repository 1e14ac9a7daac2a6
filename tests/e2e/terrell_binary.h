// Terrell end-to-end tests: which `terrell` program they run. TERRELL_TEST_BINARY, when set,
// names another build of it (scripts/sanitize.sh runs these tests against the sanitized one);
// otherwise the program built beside the tests.
#pragma once

#include <cstdlib>

namespace terrell::testing {

inline const char* terrell_binary() {
  const char* other = std::getenv("TERRELL_TEST_BINARY");
  return other != nullptr && *other != '\0' ? other : TERRELL_BUILT_BINARY;
}

}  // namespace terrell::testing
