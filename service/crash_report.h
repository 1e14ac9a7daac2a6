// Terrell service: a report on fatal signals. After install_crash_report(), SIGSEGV, SIGBUS,
// SIGILL, SIGFPE and SIGABRT write "terrell: fatal signal N; backtrace:" and the stack's frames
// (module(+offset) [address], one per line) to stderr, then re-raise the signal with its
// default action, so the exit status and any core dump are the signal's as before. For crashes
// inside drivers without symbols (Mesa's swrast_dri.so) the offsets are what addr2line or a
// debug-symbol package needs.
#pragma once

namespace terrell::service {

void install_crash_report();

}  // namespace terrell::service
