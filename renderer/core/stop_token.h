// Terrell core: when a piece of work must stop. A deadline and, optionally, a flag another
// thread raises (the service abandons a render whose client gave up, or every render when its
// drain time is over). Long work checks it between chunks (scene draws, atlas tiles, passes,
// image decodes) and returns ErrorCode::deadline_exceeded. Plain data, GL-free; the default
// never stops.
#pragma once

#include <atomic>
#include <chrono>

namespace terrell {

struct StopToken {
  using Clock = std::chrono::steady_clock;
  Clock::time_point deadline = Clock::time_point::max();
  const std::atomic<bool>* flag = nullptr;  // raised by another thread; may be null

  bool stop_requested() const {
    return (flag != nullptr && flag->load(std::memory_order_relaxed)) || Clock::now() >= deadline;
  }
  bool can_stop() const { return flag != nullptr || deadline != Clock::time_point::max(); }
};

}  // namespace terrell
