// Terrell end-to-end tests: helpers every e2e suite shares (base64 bodies, per-run folders,
// the server's command line).
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "api/base64.h"
#include "tests/support/test_support.h"
#include "tests/support/triangle_scene.h"
#include "tests/support/zero_png.h"

namespace terrell::testing {

inline std::string base64(const std::vector<std::uint8_t>& bytes) {
  return api::encode_base64(bytes);
}
inline std::string base64(const std::string& bytes) {
  return api::encode_base64(std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
}

// A fresh folder <output>/<prefix>-<name>-<pid>.
inline std::string fresh_dir(const std::string& prefix, const std::string& name) {
  const std::string d = output_dir() + "/" + prefix + "-" + name + "-" + std::to_string(::getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// `terrell serve` on 127.0.0.1, a free port, two workers, the given data folder, then `extra`.
inline std::vector<std::string> server_args(const std::string& data_dir,
                                            std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"--host",    "127.0.0.1", "--port",     "0",
                                "--workers", "2",         "--data-dir", data_dir};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// triangle_gltf with its buffer inline (a data: URI), so the document is the whole scene.
inline nlohmann::json inline_triangle_gltf() {
  return triangle_gltf("data:application/octet-stream;base64," + base64(triangle_bytes()));
}

// Gives the glTF's first primitive a base colour texture that decodes to size^2 RGBA8 from a
// PNG of a few KB (zero_png): a texture bomb. `salt` makes each scene distinct.
inline void add_texture_bomb(nlohmann::json& gltf, std::uint32_t size, int salt) {
  gltf["images"] = {{{"uri", "data:image/png;base64," + base64(zero_png(size, size))}}};
  gltf["textures"] = {{{"source", 0}}};
  gltf["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  gltf["meshes"][0]["primitives"][0]["material"] = 0;
  gltf["asset"]["generator"] = "texture bomb " + std::to_string(salt);
}

}  // namespace terrell::testing
