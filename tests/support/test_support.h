// Terrell test support: where the conformance corpus, goldens and test output live.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace terrell::testing {

// The conformance corpus (../shared/scenes by default, TERRELL_SCENES_DIR overrides), or
// nullopt when that folder does not exist. Tests that need it GTEST_SKIP() with
// scenes_dir_skip_message().
std::optional<std::string> scenes_dir();
std::string scenes_dir_skip_message();

// tests/golden in the source tree.
std::string golden_dir();
// A writable folder for actual/diff images of failing tests (created on demand).
std::string output_dir();

// Reads a whole file; empty optional when it cannot be read.
std::optional<std::vector<std::uint8_t>> read_file(const std::string& path);

}  // namespace terrell::testing
