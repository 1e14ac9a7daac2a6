#include "tests/support/test_support.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace terrell::testing {

namespace fs = std::filesystem;

static std::string configured_scenes_dir() {
  if (const char* env = std::getenv("TERRELL_SCENES_DIR"); env != nullptr && *env != '\0')
    return env;
  return TERRELL_DEFAULT_SCENES_DIR;
}

std::optional<std::string> scenes_dir() {
  std::error_code ec;
  const std::string dir = configured_scenes_dir();
  if (fs::is_directory(dir, ec)) return dir;
  return std::nullopt;
}

std::string scenes_dir_skip_message() {
  return "conformance corpus not found at '" + configured_scenes_dir() +
         "' (set TERRELL_SCENES_DIR to the folder of shared glTF scenes)";
}

std::string golden_dir() { return std::string(TERRELL_SOURCE_DIR) + "/tests/golden"; }

std::string output_dir() {
  const std::string dir = TERRELL_TEST_OUTPUT_DIR;
  std::error_code ec;
  fs::create_directories(dir, ec);
  return dir;
}

std::optional<std::vector<std::uint8_t>> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in),
                                   std::istreambuf_iterator<char>());
}

}  // namespace terrell::testing
