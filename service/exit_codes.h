// Terrell service: the exit codes of the command-line tools (`terrell render`, `terrell batch`,
// `terrell compare`), one table for all of them; the README and each --help list them.
#pragma once

#include "renderer/core/result.h"

namespace terrell::service {

enum ExitCode : int {
  kExitOk = 0,
  kExitArgs = 2,   // a bad argument: unknown option, value out of range, conflicting options
  kExitInput = 3,  // bad input: the scene (or a file it names) is missing, malformed or too big
  kExitGl = 4,     // no GL context, or the driver failed
  kExitIo = 5,     // a file could not be read or written (permissions, no such folder, a full
                   // disk, not a regular file)
};

// The help's one line on exit codes.
inline const char* exit_codes_help() {
  return "Exit codes: 2 bad argument, 3 bad scene or input, 4 GL, 5 cannot read or write a file.";
}

inline int exit_code_for(const Error& e) {
  switch (e.code) {
    case ErrorCode::invalid_argument: return kExitArgs;
    case ErrorCode::gl:
    case ErrorCode::unavailable: return kExitGl;
    case ErrorCode::io:
    case ErrorCode::insufficient_storage: return kExitIo;
    default: return kExitInput;
  }
}

}  // namespace terrell::service
