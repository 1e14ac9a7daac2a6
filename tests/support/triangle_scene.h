// Terrell tests: the smallest scene that renders, as a .gltf document, its buffer's bytes and a
// .glb, for tests that write scene files or post them. Header-only (nlohmann, GLM).
#pragma once

#include <cstdint>
#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace terrell::testing {

// A one-triangle glTF (one POSITION accessor: 3 float VEC3, 36 bytes) whose buffer is
// `buffer_uri`; lo and hi are the accessor's bounds.
inline nlohmann::json triangle_gltf(const std::string& buffer_uri,
                                    const glm::vec3& lo = glm::vec3(-1, -1, -3),
                                    const glm::vec3& hi = glm::vec3(1, 1, -3)) {
  return {{"asset", {{"version", "2.0"}}},
          {"buffers", {{{"byteLength", 36}, {"uri", buffer_uri}}}},
          {"bufferViews", {{{"buffer", 0}, {"byteLength", 36}}}},
          {"accessors",
           {{{"bufferView", 0},
             {"componentType", 5126},
             {"count", 3},
             {"type", "VEC3"},
             {"min", {lo.x, lo.y, lo.z}},
             {"max", {hi.x, hi.y, hi.z}}}}},
          {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}}},
          {"nodes", {{{"mesh", 0}}}},
          {"scenes", {{{"nodes", {0}}}}},
          {"scene", 0}};
}

// 36 bytes: the triangle triangle_gltf's accessor describes (three float VEC3 at z = -3).
inline std::string triangle_bytes() {
  const float pos[9] = {-1, -1, -3, 1, -1, -3, 0, 1, -3};
  return std::string(reinterpret_cast<const char*>(pos), sizeof pos);
}

// triangle_gltf as a GLB: the document without the buffer's URI, the triangle as its BIN chunk.
inline std::string triangle_glb() {
  nlohmann::json doc = triangle_gltf("");
  doc["buffers"][0].erase("uri");
  std::string j = doc.dump();
  while (j.size() % 4 != 0) j += ' ';
  const std::string bin = triangle_bytes();
  std::string out = "glTF";
  auto u32 = [&](std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2);
  u32(static_cast<std::uint32_t>(12 + 8 + j.size() + 8 + bin.size()));
  u32(static_cast<std::uint32_t>(j.size()));
  u32(0x4E4F534Au);  // "JSON"
  out += j;
  u32(static_cast<std::uint32_t>(bin.size()));
  u32(0x004E4942u);  // "BIN\0"
  return out + bin;
}

}  // namespace terrell::testing
