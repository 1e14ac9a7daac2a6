// Terrell core: the one way stage times are measured: milliseconds of the steady clock.
#pragma once

#include <chrono>

namespace terrell {

using Clock = std::chrono::steady_clock;

// Milliseconds from t0 to now.
inline double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace terrell
