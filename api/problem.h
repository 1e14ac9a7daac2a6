// Terrell api: RFC 9457 problem details (application/problem+json) for every error the HTTP
// service returns, and the mapping from ErrorCode to HTTP status.
#pragma once

#include <string>

#include "renderer/core/result.h"

namespace terrell::api {

struct Problem {
  int status = 500;
  std::string type;    // URI reference naming the problem type, e.g. "/problems/invalid-argument"
  std::string title;   // short, the same for every problem of the type
  std::string detail;  // this occurrence, human-readable
  std::string field;   // the offending field's path ("observer.velocity"); empty if none
  int retry_after_s = 0;  // > 0: send Retry-After (overload)
};

// invalid_argument 400 (but 422 for well-typed values we cannot honour; see below),
// invalid_scene / unsupported / limit_exceeded 422 (limit_exceeded on bytes: 413),
// not_found 404, unauthorized 401, too_large 413, unsupported_media 415, overloaded 503 (+ Retry-After),
// deadline_exceeded 503, unavailable 503, io / gl / internal 500.
// `malformed` marks a 400 (unparseable body, wrong JSON type); otherwise invalid_argument is
// a value we cannot honour (|beta| >= 1, zero image) and maps to 422.
Problem problem_from_error(const Error& error, bool malformed = false);

Problem make_problem(int status, std::string title, std::string detail, std::string field = {});

// {"type", "title", "status", "detail", "field"?} as compact JSON.
std::string to_json(const Problem& problem);

// A problem's JSON with "instance" set (RFC 9457: which occurrence); unchanged if it is not a
// JSON object.
std::string with_instance(const std::string& problem_json, const std::string& instance);

}  // namespace terrell::api
