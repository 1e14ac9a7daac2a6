// Terrell service: the access log (see access_log.h).
#include "service/access_log.h"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <random>

#include <nlohmann/json.hpp>

namespace terrell::service {

namespace {

bool sane_id_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == ':' || c == '-';
}

// Text fields are printed as they are when they hold no space, quote or control character,
// else quoted with JSON's escapes, so that a line always splits into its fields.
std::string field(const std::string& s) {
  if (s.empty()) return "-";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f || c == '"' || c == '\\') return nlohmann::json(s).dump();
  }
  return s;
}

}  // namespace

std::string request_id(const std::string& from_client) {
  if (!from_client.empty() && from_client.size() <= 128) {
    bool sane = true;
    for (const char c : from_client) sane = sane && sane_id_char(c);
    if (sane) return from_client;
  }
  thread_local std::mt19937_64 rng{std::random_device{}()};
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rng()));
  return buf;
}

std::string log_time_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

std::string format_access(const AccessRecord& r, LogFormat format) {
  char ms[32];
  std::snprintf(ms, sizeof ms, "%.1f", r.duration_ms);
  if (format == LogFormat::json) {
    nlohmann::ordered_json j;
    j["time"] = r.time;
    j["request_id"] = r.request_id;
    j["client"] = r.client;
    j["method"] = r.method;
    j["path"] = r.path;
    j["status"] = r.status;
    j["bytes"] = r.bytes;
    j["duration_ms"] = std::stod(ms);  // the text line's rounding, so both say the same
    if (!r.server_timing.empty()) j["server_timing"] = r.server_timing;
    if (!r.batch.empty()) j["batch"] = r.batch;
    if (!r.principal.empty()) j["principal"] = r.principal;
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  std::string line = r.time + " " + field(r.request_id) + " " + field(r.client) + " " +
                     field(r.method) + " " + field(r.path) + " " + std::to_string(r.status) + " " +
                     std::to_string(r.bytes) + " " + ms + "ms";
  if (!r.batch.empty()) line += " batch=" + field(r.batch);
  if (!r.principal.empty()) line += " principal=" + field(r.principal);
  if (!r.server_timing.empty()) line += " timing=" + field(r.server_timing);
  return line;
}

void write_access(std::ostream& out, const AccessRecord& r, LogFormat format) {
  if (format == LogFormat::off) return;
  const std::string line = format_access(r, format) + "\n";
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  out << line << std::flush;
}

}  // namespace terrell::service
