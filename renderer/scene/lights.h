// Terrell scene loader, internal: the document's KHR_lights_punctual lights, read from its JSON.
// Positions and directions come later, from the nodes that use them (nodes.h).
#pragma once

#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/gltf_values.h"
#include "renderer/scene/scene.h"

namespace terrell::scene::detail {

Result<std::vector<Light>> parse_lights(const json& doc);

}  // namespace terrell::scene::detail
