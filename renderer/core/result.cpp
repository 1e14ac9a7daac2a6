#include "renderer/core/result.h"

namespace terrell {

const char* to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::invalid_argument: return "invalid_argument";
    case ErrorCode::invalid_scene: return "invalid_scene";
    case ErrorCode::unsupported: return "unsupported";
    case ErrorCode::limit_exceeded: return "limit_exceeded";
    case ErrorCode::not_found: return "not_found";
    case ErrorCode::overloaded: return "overloaded";
    case ErrorCode::deadline_exceeded: return "deadline_exceeded";
    case ErrorCode::unavailable: return "unavailable";
    case ErrorCode::too_large: return "too_large";
    case ErrorCode::unsupported_media: return "unsupported_media";
    case ErrorCode::insufficient_storage: return "insufficient_storage";
    case ErrorCode::io: return "io";
    case ErrorCode::gl: return "gl";
    case ErrorCode::unauthorized: return "unauthorized";
    case ErrorCode::internal: return "internal";
  }
  return "unknown";
}

}  // namespace terrell
