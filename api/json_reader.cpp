// Terrell api: typed reads of a parsed document (see json_reader.h).
#include "api/json_reader.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "api/base64.h"

namespace terrell::api {

Status read_base64(Reader& rd, const json& value, const std::string& field, std::size_t max_bytes,
                   std::vector<std::uint8_t>* out) {
  if (!value.is_string()) return rd.wrong(field, "must be a base64 string");
  const auto& text = value.get_ref<const std::string&>();
  if (base64_decoded_size(text) > max_bytes) {
    return make_error(ErrorCode::too_large,
                      field + " decodes to more than " + std::to_string(max_bytes) + " bytes",
                      field);
  }
  auto bytes = decode_base64(text);
  if (!bytes) return rd.wrong(field, bytes.error().message);
  if (bytes->size() > max_bytes) {
    return make_error(ErrorCode::too_large,
                      field + " decodes to " + std::to_string(bytes->size()) + " bytes; at most " +
                          std::to_string(max_bytes) + " bytes are allowed",
                      field);
  }
  *out = std::move(*bytes);
  return {};
}

// {"id"} (when allowed) | {"glb_base64"} | {"gltf"}: exactly one.

void set_flag(bool* malformed, bool value) {
  if (malformed != nullptr) *malformed = value;
}

}  // namespace terrell::api
