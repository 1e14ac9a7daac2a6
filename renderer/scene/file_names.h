// Terrell scene file names: rules on the names of a FileSet (loader.h) that need nothing but the
// name. Header-only and dependency-free (no GL, no tinygltf), so that api/ can share them.
#pragma once

#include <cstddef>
#include <string_view>

namespace terrell::scene {

// Whether `s` ends with `suffix`, ignoring ASCII case in `s`; `suffix` must be lower case.
inline bool ends_with_ci(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    const char a = s[s.size() - suffix.size() + i];
    const char lower = (a >= 'A' && a <= 'Z') ? static_cast<char>(a - 'A' + 'a') : a;
    if (lower != suffix[i]) return false;
  }
  return true;
}

// Whether `name` is a glTF main file by its name: it ends with ".gltf" or ".glb", in any case.
inline bool is_gltf_name(std::string_view name) {
  return ends_with_ci(name, ".gltf") || ends_with_ci(name, ".glb");
}

}  // namespace terrell::scene
