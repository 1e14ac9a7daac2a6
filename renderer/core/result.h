// Terrell core: typed errors and Result<T>, the way every fallible call at an edge reports.
// Nothing in the renderer throws across module boundaries: functions that can fail on user
// input or on the platform return Result<T>, which holds either a value or an Error.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace terrell {

// What kind of failure, in the renderer's own terms. How each kind reaches a client (an HTTP
// status, a CLI exit code) is decided above the renderer: api/problem.h, service/cli.cpp.
enum class ErrorCode {
  invalid_argument,      // a parameter is malformed or out of range (e.g. |beta| >= 1)
  invalid_scene,         // the glTF is malformed or breaks the spec
  unsupported,           // valid input we do not support (extensionsRequired, ...)
  limit_exceeded,        // over a configured limit (bytes, pixels, vertices, ...)
  not_found,             // a named thing does not exist
  unauthorized,          // no credentials, or ones that are not known
  overloaded,            // the work queue is full: try again later
  deadline_exceeded,     // the work's deadline passed (or it was cancelled) before it was done
  unavailable,           // nothing can do the work now (no GL context, shutting down)
  too_large,             // an input over its byte limit as a whole (a body, an upload)
  unsupported_media,     // an input in a format that is not accepted
  insufficient_storage,  // the data folder is over its quota or its disk is full
  io,                    // reading or writing failed
  gl,                    // the GL context or driver failed
  internal,              // a bug
};

const char* to_string(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::internal;
  std::string message;  // human-readable, names the problem
  std::string field;    // offending field path ("observer.velocity", "accessors[3]"), may be empty
};

inline Error make_error(ErrorCode code, std::string message, std::string field = {}) {
  return Error{code, std::move(message), std::move(field)};
}

// Either a T or an Error. Deliberately small: has_value(), value(), error(), operator bool.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}  // NOLINT: implicit by design
  bool has_value() const { return v_.index() == 0; }
  explicit operator bool() const { return has_value(); }
  T& value() & {
    assert(has_value());
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(has_value());
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(has_value());
    return std::get<0>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  const Error& error() const {
    assert(!has_value());
    return std::get<1>(v_);
  }

 private:
  std::variant<T, Error> v_;
};

// Result<void>: success or an Error.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT: implicit by design
  bool has_value() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const {
    assert(!ok_);
    return error_;
  }

 private:
  Error error_;
  bool ok_ = true;
};

using Status = Result<void>;

}  // namespace terrell
