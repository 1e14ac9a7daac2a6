// Terrell service: `terrell batch FILE --out DIR [--shard i/n]`, a batch rendered locally with
// its own GL context, without the HTTP service. FILE is a POST /v1/batches body; frames k with
// k % n == i are written to DIR/frame_%06d.<png|exr> (temporary name, then renamed), frames
// already there are skipped, so a restarted job (a Kubernetes pod of an indexed Job) resumes.
// Per-frame timings go to DIR/timings_shard_<i>_of_<n>.json.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <string>

#include "renderer/core/result.h"

namespace terrell::service {

// One shard of a batch: frames k with k % count == index.
struct Shard {
  int index = 0;
  int count = 1;
};

// Parses "i/n" with 0 <= i < n, n >= 1 (decimal digits only). Inline so that tests need no
// more than this header.
inline Result<Shard> parse_shard(const std::string& text) {
  auto bad = [&] {
    return make_error(ErrorCode::invalid_argument,
                      "--shard expects i/n with 0 <= i < n (got '" + text + "')", "shard");
  };
  const auto slash = text.find('/');
  if (slash == std::string::npos) return bad();
  auto number = [](const std::string& s, int* out) {
    if (s.empty() || s.size() > 9) return false;
    for (char c : s) {
      if (c < '0' || c > '9') return false;
    }
    *out = static_cast<int>(std::strtol(s.c_str(), nullptr, 10));
    return true;
  };
  Shard shard;
  if (!number(text.substr(0, slash), &shard.index) ||
      !number(text.substr(slash + 1), &shard.count)) {
    return bad();
  }
  if (shard.count < 1 || shard.index >= shard.count) return bad();
  return shard;
}

inline bool in_shard(std::size_t frame, const Shard& shard) {
  return frame % static_cast<std::size_t>(shard.count) == static_cast<std::size_t>(shard.index);
}

// The help text of `terrell batch` (its options and notes).
std::string batch_usage();

// Runs `terrell batch`; argv[first_arg] is the first argument after "batch". Returns the exit
// code: 0, 2 (bad argument), 3 (bad input: batch file, scene, writing DIR), 4 (GL).
int run_batch_cli(int argc, char** argv, int first_arg);

}  // namespace terrell::service
