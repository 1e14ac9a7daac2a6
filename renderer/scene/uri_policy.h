// Terrell scene loader, internal: which URIs a glTF may name and the FileSet keys they become.
// percent_decode and resolve_uri (loader.h) are the rule for one URI; check_uris applies it to
// every buffer and image of the document before tinygltf runs. Of data: URIs, only the base64
// forms tinygltf 2.7 decodes itself are allowed.
#pragma once

#include <map>
#include <string>

#include "renderer/core/result.h"
#include "renderer/scene/gltf_values.h"
#include "renderer/scene/loader.h"

namespace terrell::scene::detail {

// Checks every external URI and returns the map "name tinygltf will ask for" -> FileSet key.
Result<std::map<std::string, std::string>> check_uris(const json& doc, const FileSet& files);

}  // namespace terrell::scene::detail
