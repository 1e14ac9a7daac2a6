// Terrell scene loader: reading values out of the glTF (see gltf_values.h).

#include "renderer/scene/gltf_values.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

const json* member(const json& obj, const char* key) {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

double json_number(const json* obj, const char* key, double fallback) {
  if (obj == nullptr) return fallback;
  const json* v = member(*obj, key);
  return (v != nullptr && v->is_number()) ? v->get<double>() : fallback;
}

glm::vec2 json_vec2(const json* obj, const char* key, glm::vec2 fallback) {
  if (obj == nullptr) return fallback;
  const json* v = member(*obj, key);
  if (v == nullptr || !v->is_array() || v->size() != 2 || !(*v)[0].is_number() ||
      !(*v)[1].is_number()) {
    return fallback;
  }
  return {(*v)[0].get<float>(), (*v)[1].get<float>()};
}

const json* extension(const json* obj, const char* name) {
  if (obj == nullptr) return nullptr;
  const json* ext = member(*obj, "extensions");
  return ext == nullptr ? nullptr : member(*ext, name);
}

glm::vec4 to_vec4(const std::vector<double>& v, glm::vec4 fallback) {
  if (v.size() != 4) return fallback;
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]),
          static_cast<float>(v[3])};
}
glm::vec3 to_vec3(const std::vector<double>& v, glm::vec3 fallback) {
  if (v.size() != 3) return fallback;
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

Status check_float_range(double value, const std::string& field) {
  if (std::abs(value) <= static_cast<double>(std::numeric_limits<float>::max())) return {};
  return scene_error(field, "must be a finite number within the 32-bit float range (got " +
                                number_text(value) + ")");
}

}  // namespace terrell::scene::detail
