// Terrell scene loader, internal: which URIs a glTF may name and the FileSet keys they become.
// percent_decode and resolve_uri (loader.h) are the rule for one URI; check_uris applies it to
// every buffer and image of the document before tinygltf runs. Of data: URIs, only the base64
// forms tinygltf 2.7 decodes itself are allowed.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/gltf_values.h"
#include "renderer/scene/loader.h"

namespace terrell::scene::detail {

// Every external (not data:) URI of the document's buffers and images, in document order, each
// through the URI policy (uri_to_key); data: URIs are checked to be decodable and not listed.
Result<std::vector<FileReference>> external_references(const json& doc);

// Checks every external URI and returns the map "name tinygltf will ask for" -> FileSet key.
Result<std::map<std::string, std::string>> check_uris(const json& doc, const FileSet& files);

}  // namespace terrell::scene::detail
