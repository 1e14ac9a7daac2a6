// Terrell end-to-end tests: helpers every e2e suite shares (base64 bodies, per-run folders,
// the server's command line).
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "api/request_json.h"
#include "tests/support/test_support.h"

namespace terrell::testing {

inline std::string base64(const std::vector<std::uint8_t>& bytes) {
  return api::encode_base64(bytes);
}
inline std::string base64(const std::string& bytes) {
  return api::encode_base64(std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
}

// A fresh folder <output>/<prefix>-<name>-<pid>.
inline std::string fresh_dir(const std::string& prefix, const std::string& name) {
  const std::string d = output_dir() + "/" + prefix + "-" + name + "-" + std::to_string(::getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// `terrell serve` on 127.0.0.1, a free port, two workers, the given data folder, then `extra`.
inline std::vector<std::string> server_args(const std::string& data_dir,
                                            std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"--host",    "127.0.0.1", "--port",     "0",
                                "--workers", "2",         "--data-dir", data_dir};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

}  // namespace terrell::testing
