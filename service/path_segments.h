// Terrell service: a request path as the router matches it, its non-empty segments
// ("/v1/batches/abc/frames/3" and "//v1/batches/abc/frames/3/" are both {"v1", "batches",
// "abc", "frames", "3"}). The routes and the access policy read paths through this alone, so
// what a path means to one is what it means to the other.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

namespace terrell::service {

inline std::vector<std::string> path_segments(const std::string& path) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < path.size()) {
    const std::size_t j = std::min(path.find('/', i), path.size());
    if (j > i) out.push_back(path.substr(i, j - i));
    i = j + 1;
  }
  return out;
}

}  // namespace terrell::service
