// Terrell service: fatal-signal report (see crash_report.h).
#include "service/crash_report.h"

#include <execinfo.h>
#include <signal.h>
#include <unistd.h>

#include <cstring>

namespace terrell::service {

namespace {

constexpr int kSignals[] = {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT};
// The handler runs on its own stack, so a stack overflow is reported too.
alignas(16) char g_alt_stack[64 * 1024];

void write_str(const char* s) {
  const ssize_t n = ::write(STDERR_FILENO, s, std::strlen(s));
  (void)n;
}

// Async-signal-safe: write(2), backtrace(3) (its library is loaded at install time) and
// backtrace_symbols_fd(3), which does not allocate.
void on_fatal_signal(int sig) {
  char number[16];
  int len = 0;
  for (int v = sig; v > 0 && len < 15; v /= 10) number[len++] = static_cast<char>('0' + v % 10);
  char text[16];
  for (int i = 0; i < len; ++i) text[i] = number[len - 1 - i];
  text[len] = '\0';
  write_str("terrell: fatal signal ");
  write_str(text);
  write_str("; backtrace:\n");
  void* frames[64];
  const int n = ::backtrace(frames, 64);
  ::backtrace_symbols_fd(frames, n, STDERR_FILENO);
  ::raise(sig);  // the handler was reset on entry (SA_RESETHAND): the default action follows
}

}  // namespace

void install_crash_report() {
#if defined(__SANITIZE_ADDRESS__)
  return;  // AddressSanitizer's own report on SIGSEGV says more
#endif
  void* warm[1];
  (void)::backtrace(warm, 1);  // loads the unwinder now, not inside the handler
  stack_t ss{};
  ss.ss_sp = g_alt_stack;
  ss.ss_size = sizeof g_alt_stack;
  ::sigaltstack(&ss, nullptr);
  struct sigaction sa {};
  sa.sa_handler = on_fatal_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_ONSTACK | SA_RESETHAND;
  for (int sig : kSignals) ::sigaction(sig, &sa, nullptr);
}

}  // namespace terrell::service
