// Terrell service: command-line progress (see progress.h).
#include "service/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <utility>

namespace terrell::service {

namespace {

constexpr auto kTerminalEvery = std::chrono::milliseconds(200);
constexpr auto kLogEvery = std::chrono::seconds(5);
constexpr int kBarWidth = 24;

std::string clock_text(double seconds) {
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  }
  return buf;
}

}  // namespace

Progress::Progress(std::ostream& out, bool terminal, std::string what, std::size_t total,
                   Clock::time_point start)
    : out_(out),
      terminal_(terminal),
      what_(std::move(what)),
      total_(total),
      start_(start),
      last_(start) {}

std::string Progress::line(std::size_t done, std::size_t total, double seconds, int bar_width) {
  std::string text;
  if (bar_width > 0) {
    const auto filled =
        total == 0 ? bar_width
                   : static_cast<int>(static_cast<double>(bar_width) * static_cast<double>(done) /
                                      static_cast<double>(total));
    text = "[" + std::string(static_cast<std::size_t>(filled), '#') +
           std::string(static_cast<std::size_t>(bar_width - filled), '.') + "] ";
  }
  text += std::to_string(done) + "/" + std::to_string(total) + " frames";
  if (done > 0 && seconds > 0.0) {
    const double rate = static_cast<double>(done) / seconds;
    char buf[48];
    std::snprintf(buf, sizeof buf, "  %.2f frames/s", rate);
    text += buf;
    text += "  " + clock_text(static_cast<double>(total - done) / rate) + " left";
  }
  return text;
}

void Progress::update(std::size_t done, Clock::time_point now) {
  const bool last = done >= total_;
  if (!last && now - last_ < (terminal_ ? kTerminalEvery : kLogEvery)) return;
  if (!terminal_ && last) return;  // the caller's summary line says it
  last_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  if (terminal_) {
    out_ << "\r" << what_ << ": " << line(done, total_, seconds, kBarWidth) << "\x1b[K"
         << std::flush;
    drawn_ = true;
  } else {
    out_ << what_ << ": " << line(done, total_, seconds, 0) << "\n" << std::flush;
  }
}

void Progress::finish() {
  if (drawn_) out_ << "\r\x1b[K" << std::flush;
  drawn_ = false;
}

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

}  // namespace terrell::service
