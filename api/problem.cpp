// Terrell api: RFC 9457 problem details and the ErrorCode -> HTTP status mapping (see problem.h).
#include "api/problem.h"

#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace terrell::api {

namespace {

// "invalid_argument" -> "invalid-argument".
std::string dashed(const char* code) {
  std::string s(code);
  for (char& c : s) {
    if (c == '_') c = '-';
  }
  return s;
}

const char* title_for(ErrorCode code, bool malformed) {
  switch (code) {
    case ErrorCode::invalid_argument: return malformed ? "Malformed request" : "Invalid argument";
    case ErrorCode::invalid_scene: return "Invalid scene";
    case ErrorCode::unsupported: return "Unsupported";
    case ErrorCode::limit_exceeded: return "Limit exceeded";
    case ErrorCode::not_found: return "Not found";
    case ErrorCode::unauthorized: return "Unauthorized";
    case ErrorCode::overloaded: return "Overloaded";
    case ErrorCode::deadline_exceeded: return "Deadline exceeded";
    case ErrorCode::unavailable: return "Service unavailable";
    case ErrorCode::too_large: return "Payload too large";
    case ErrorCode::unsupported_media: return "Unsupported media type";
    case ErrorCode::insufficient_storage: return "Insufficient storage";
    case ErrorCode::io: return "I/O error";
    case ErrorCode::gl: return "Rendering error";
    case ErrorCode::internal: return "Internal error";
  }
  return "Internal error";
}

// A limit on bytes (body, upload, files) is a 413; limits on pixels, vertices, ... are 422.
bool about_bytes(const Error& error) {
  return error.message.find("byte") != std::string::npos ||
         error.field.find("byte") != std::string::npos;
}

int status_for(const Error& error, bool malformed) {
  switch (error.code) {
    case ErrorCode::invalid_argument: return malformed ? 400 : 422;
    case ErrorCode::invalid_scene: return 422;
    case ErrorCode::unsupported: return 422;
    case ErrorCode::limit_exceeded: return about_bytes(error) ? 413 : 422;
    case ErrorCode::not_found: return 404;
    case ErrorCode::unauthorized: return 401;
    case ErrorCode::too_large: return 413;
    case ErrorCode::unsupported_media: return 415;
    case ErrorCode::overloaded: return 503;
    case ErrorCode::deadline_exceeded: return 503;
    case ErrorCode::unavailable: return 503;
    case ErrorCode::insufficient_storage: return 507;
    case ErrorCode::io: return 500;
    case ErrorCode::gl: return 500;
    case ErrorCode::internal: return 500;
  }
  return 500;
}

const char* title_for_status(int status) {
  switch (status) {
    case 400: return "Bad request";
    case 404: return "Not found";
    case 405: return "Method not allowed";
    case 406: return "Not acceptable";
    case 409: return "Conflict";
    case 413: return "Payload too large";
    case 415: return "Unsupported media type";
    case 422: return "Unprocessable content";
    case 429: return "Too many requests";
    case 500: return "Internal error";
    case 503: return "Service unavailable";
    case 507: return "Insufficient storage";
    default: return "Error";
  }
}

}  // namespace

Problem problem_from_error(const Error& error, bool malformed) {
  Problem p;
  const bool bad_body = malformed && error.code == ErrorCode::invalid_argument;
  p.status = status_for(error, malformed);
  p.type =
      "/problems/" + (bad_body ? std::string("malformed-request") : dashed(to_string(error.code)));
  p.title = title_for(error.code, malformed);
  p.detail = error.message;
  p.field = error.field;
  if (error.code == ErrorCode::overloaded) p.retry_after_s = 1;
  return p;
}

Problem make_problem(int status, std::string title, std::string detail, std::string field) {
  Problem p;
  p.status = status;
  if (title.empty()) title = title_for_status(status);
  p.type = "about:blank";  // RFC 9457: no semantics beyond the status code
  p.title = std::move(title);
  p.detail = std::move(detail);
  p.field = std::move(field);
  return p;
}

std::string to_json(const Problem& problem) {
  nlohmann::ordered_json j;
  j["type"] = problem.type.empty() ? std::string("about:blank") : problem.type;
  j["title"] = problem.title;
  j["status"] = problem.status;
  j["detail"] = problem.detail;
  if (!problem.field.empty()) j["field"] = problem.field;
  // Invalid UTF-8 in a message (a client's bytes echoed back) must not throw.
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string with_instance(const std::string& problem_json, const std::string& instance) {
  auto j = nlohmann::ordered_json::parse(problem_json, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return problem_json;
  j["instance"] = instance;
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace terrell::api
