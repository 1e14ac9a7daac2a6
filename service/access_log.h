// Terrell service: one access-log line per HTTP request, to stderr, as text for people or as
// JSON lines for log collectors (--log-format). A line says when, which request (its id, also
// sent back as X-Request-Id and as the problem's `instance`), who (address, token's
// principal), what, the answer, how long
// it took and, for renders, the stage timings of its Server-Timing header.
#pragma once

#include <array>
#include <cstddef>
#include <ostream>
#include <string>

#include "renderer/core/enum_names.h"

namespace terrell::service {

enum class LogFormat { text, json, off };
inline constexpr std::array<EnumName<LogFormat>, 3> kLogFormatNames{{
    {LogFormat::text, "text"},
    {LogFormat::json, "json"},
    {LogFormat::off, "off"},
}};

inline Result<LogFormat> parse_log_format(const std::string& name) {
  return parse_enum(kLogFormatNames, name, "log format", "log-format");
}

inline const char* to_string(LogFormat f) { return enum_name(kLogFormatNames, f, "text"); }

struct AccessRecord {
  std::string time;  // ISO 8601 UTC, milliseconds
  std::string request_id;
  std::string client;  // address
  std::string method;
  std::string path;
  int status = 0;
  std::size_t bytes = 0;      // the body sent (0 for HEAD)
  double duration_ms = 0.0;   // from the request head to the last byte written
  std::string server_timing;  // the answer's Server-Timing, when it has one
  std::string batch;          // the batch the request concerned, when one
  std::string principal;      // the token it came with (access_policy.h), when one
};

// The request id to use: the client's X-Request-Id when it is 1 to 128 characters of
// [A-Za-z0-9._:-], else a new random one (16 hex digits).
std::string request_id(const std::string& from_client);

// The current time as the log writes it.
std::string log_time_now();

// One line (no newline) in the given format.
std::string format_access(const AccessRecord& r, LogFormat format);

// Writes the line to `out` under a lock shared by every writer of the process.
void write_access(std::ostream& out, const AccessRecord& r, LogFormat format);

}  // namespace terrell::service
