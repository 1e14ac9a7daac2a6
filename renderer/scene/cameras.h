// Terrell scene loader, internal: the document's cameras, checked and converted. Their poses come
// later, from the nodes that use them (nodes.h).
#pragma once

#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/gltf_values.h"
#include "renderer/scene/scene.h"
#include "renderer/scene/tinygltf_config.h"

namespace terrell::scene::detail {

// Camera numbers. What glTF 2.0 forbids is refused, not clamped: such a camera has no reading
// its author could have meant, and a guess would render a view nobody asked for. Refused:
// perspective yfov <= 0, znear <= 0, and aspectRatio <= 0 or zfar <= znear where given;
// orthographic xmag or ymag = 0, znear < 0, zfar <= znear; anything beyond the float range.
// yfov >= pi is refused as well (the spec says only SHOULD, but no perspective camera shows half
// a sphere). The one clamp: yfov in [179, 180) degrees is legal glTF yet wider than a request's
// fov_y may be (api/render_request.cpp), and the default view takes the scene camera's yfov, so
// it is narrowed to that bound with a warning rather than refusing a valid file.
//
// Every camera is checked, used by a node or not, as every accessor is: the file is invalid.
// `doc` is the document's JSON; narrowing a yfov adds to `warnings`.
Result<std::vector<Camera>> convert_cameras(const tinygltf::Model& model, const json& doc,
                                            std::vector<std::string>& warnings);

}  // namespace terrell::scene::detail
