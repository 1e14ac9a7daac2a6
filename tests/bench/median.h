// terrell_bench's statistic: the median of a set of times (0 for none).
#pragma once

#include <algorithm>
#include <vector>

namespace terrell::bench {

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

}  // namespace terrell::bench
