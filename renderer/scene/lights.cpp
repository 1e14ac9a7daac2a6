// Terrell scene loader: KHR_lights_punctual lights (see lights.h).

#include "renderer/scene/lights.h"

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

Result<std::vector<Light>> parse_lights(const json& doc) {
  std::vector<Light> lights;
  const json* ext = extension(&doc, "KHR_lights_punctual");
  if (ext == nullptr) return lights;
  const json* arr = member(*ext, "lights");
  if (arr == nullptr) return lights;
  const std::string base = "extensions.KHR_lights_punctual.lights";
  if (!arr->is_array()) return scene_error(base, "must be an array");
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const json& l = (*arr)[i];
    const std::string path = at(base, i);
    if (!l.is_object()) return scene_error(path, "must be an object");
    Light out;
    const json* type = member(l, "type");
    const std::string t = (type && type->is_string()) ? type->get<std::string>() : "";
    if (t == "directional") {
      out.type = Light::Type::directional;
    } else if (t == "point") {
      out.type = Light::Type::point;
    } else if (t == "spot") {
      out.type = Light::Type::spot;
    } else {
      return scene_error(path + ".type", "light type must be directional, point or spot");
    }
    if (const json* c = member(l, "color"); c && c->is_array() && c->size() == 3) {
      for (int k = 0; k < 3; ++k) {
        if ((*c)[static_cast<std::size_t>(k)].is_number()) {
          out.color[k] = (*c)[static_cast<std::size_t>(k)].get<float>();
        }
      }
    }
    out.intensity = static_cast<float>(json_number(&l, "intensity", 1.0));
    out.range = static_cast<float>(json_number(&l, "range", 0.0));
    if (const json* spot = member(l, "spot")) {
      out.inner_cone_angle = static_cast<float>(json_number(spot, "innerConeAngle", 0.0));
      out.outer_cone_angle = static_cast<float>(json_number(spot, "outerConeAngle", 0.7853981634));
    }
    if (out.intensity < 0.0f || out.range < 0.0f) {
      return scene_error(path, "intensity and range must not be negative");
    }
    lights.push_back(out);
  }
  return lights;
}

}  // namespace terrell::scene::detail
