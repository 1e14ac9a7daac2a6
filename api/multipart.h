// Terrell api: multipart/form-data framing (RFC 7578 over RFC 2046): a body split into its parts.
// What the parts mean for a request: multipart_request.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "renderer/core/result.h"

namespace terrell::api {

// One part of a multipart/form-data body.
struct Part {
  std::string name;          // Content-Disposition name
  std::string filename;      // Content-Disposition filename (may be empty)
  std::string content_type;  // the part's Content-Type (may be empty)
  std::vector<std::uint8_t> bytes;
};

// Parses multipart/form-data given the Content-Type header value (which carries the boundary).
// Bounded: at most `max_parts` parts; malformed framing is an error.
Result<std::vector<Part>> parse_multipart(const std::string& content_type, const std::string& body,
                                          std::size_t max_parts = 1000);

}  // namespace terrell::api
