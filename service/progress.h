// Terrell service: progress of a long command-line run (`terrell batch`) on stderr. On a
// terminal, one line redrawn in place (a bar, frames done, rate, time left), at most a few times
// a second; elsewhere (a log, CI, a pipe) a plain line every few seconds, so logs stay short.
#pragma once

#include <chrono>
#include <cstddef>
#include <ostream>
#include <string>

namespace terrell::service {

class Progress {
 public:
  using Clock = std::chrono::steady_clock;

  // `what` names the run ("terrell batch"); `total` is the number of steps (frames) ahead.
  Progress(std::ostream& out, bool terminal, std::string what, std::size_t total,
           Clock::time_point start = Clock::now());

  // Step `done` of total finished at `now`: prints when it is time to.
  void update(std::size_t done, Clock::time_point now = Clock::now());

  // Clears the terminal line (the caller then prints its summary).
  void finish();

  // The text of one report: "[#####.....] 12/48 frames  3.1 frames/s  0:11 left".
  static std::string line(std::size_t done, std::size_t total, double seconds, int bar_width);

 private:
  std::ostream& out_;
  bool terminal_;
  std::string what_;
  std::size_t total_;
  Clock::time_point start_;
  Clock::time_point last_;
  bool drawn_ = false;
};

// Whether stderr is a terminal.
bool stderr_is_terminal();

}  // namespace terrell::service
