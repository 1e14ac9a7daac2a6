// Terrell api (internal to the api's readers): a body parsed into a JSON document, bounded. The
// parse goes through a SAX handler that builds the document while rejecting duplicate keys and
// nesting deeper than the limit; a NUL byte and anything that is not JSON are errors too, all of
// them a malformed body. Paths name members the way the errors do ("observer.velocity[1]").
#pragma once

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "renderer/core/result.h"

namespace terrell::api {

using json = nlohmann::json;

// Parses `text` into a document; every failure is a malformed body.
Result<json> parse_document(const std::string& text, std::size_t max_depth);

std::string member_path(const std::string& parent, const std::string& key);  // "parent.key"
std::string index_path(const std::string& parent, std::size_t i);            // "parent[i]"

// nlohmann's messages start with "[json.exception.parse_error.101] "; the rest is the useful part.
std::string strip_exception_id(const std::string& what);

}  // namespace terrell::api
