// Terrell scene loader, internal: the JSON stage, before tinygltf sees the document. tinygltf 2.7
// truncates out-of-range integers and reads images from bufferViews it has not checked, so these
// checks run first, on nlohmann's parse of the document; their errors carry the glTF path.
// URIs are checked by check_uris (uri_policy.h).
#pragma once

#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/gltf_values.h"

namespace terrell::scene::detail {

// The error for a main file nlohmann refuses (`text` its JSON, `name` the file): names the field
// when a number overflows a double, else says the file is not a glTF JSON document.
Error json_parse_error(const std::string& text, const std::string& name);

// extensionsRequired must list only supported extensions; unsupported ones in extensionsUsed
// become warnings.
Status check_extensions(const json& doc, std::vector<std::string>& warnings);

// Integer fields that tinygltf would truncate or silently drop.
Status check_integer_fields(const json& doc);

// Cross references between top-level arrays, checked on the JSON so that errors carry the glTF
// path (tinygltf checks a few of them too, with less precise messages, and reads images from
// bufferViews before checking the view's buffer index). Runs after check_integer_fields.
Status check_references(const json& doc);

}  // namespace terrell::scene::detail
