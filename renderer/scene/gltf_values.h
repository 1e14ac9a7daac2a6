// Terrell scene loader, internal: reading values out of the glTF. JSON members and extension
// objects (nlohmann's parse of the document), numbers and vectors with fallbacks, tinygltf's
// double vectors as glm, and the float range every number stored in a Scene must fit.
#pragma once

#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>
#include <nlohmann/json_fwd.hpp>

#include "renderer/core/result.h"

namespace terrell::scene::detail {

using json = nlohmann::json;

// obj[key] when obj is an object holding key; nullptr otherwise.
const json* member(const json& obj, const char* key);

// obj[key] as a number; `fallback` when obj is null or the member is absent or not a number.
double json_number(const json* obj, const char* key, double fallback);

// obj[key] as an array of two numbers; `fallback` otherwise.
glm::vec2 json_vec2(const json* obj, const char* key, glm::vec2 fallback);

// obj.extensions[name]; nullptr when obj is null or has no such extension.
const json* extension(const json* obj, const char* name);

// tinygltf's numbers as a glm vector; `fallback` unless there are exactly 4 (3) of them.
glm::vec4 to_vec4(const std::vector<double>& v, glm::vec4 fallback);
glm::vec3 to_vec3(const std::vector<double>& v, glm::vec3 fallback);

// `value` as "%.9g", for messages.
std::string number_text(double value);

// Scene numbers are stored as float: finite in the JSON is not enough.
Status check_float_range(double value, const std::string& field);

}  // namespace terrell::scene::detail
