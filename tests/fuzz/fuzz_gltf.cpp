// Terrell fuzz target: scene loading. The input is one glTF file: a .glb when it starts with the
// GLB magic "glTF", else a .gltf (JSON). Loaded from memory with tight limits, so a hostile
// scene can only be refused, never crash or allocate beyond the limits.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "renderer/scene/loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using terrell::scene::FileSet;
  const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  FileSet files;
  files[glb ? "scene.glb" : "scene.gltf"] = std::vector<std::uint8_t>(data, data + size);
  terrell::scene::LoadOptions options;
  options.limits.max_total_bytes = 8u << 20;
  options.limits.max_nodes = 4096;
  options.limits.max_primitives = 4096;
  options.limits.max_vertices = 1u << 20;
  options.limits.max_triangles = 1u << 20;
  options.limits.max_texture_dimension = 1024;
  options.limits.max_decoded_texture_bytes = 16u << 20;
  auto scene = terrell::scene::load_gltf(files, options);
  if (scene) {
    // Touch what a renderer would read.
    volatile std::size_t n = scene->stats.triangles;
    (void)n;
  }
  // The URI helpers on the raw input too (they see user strings).
  const std::string s(reinterpret_cast<const char*>(data), size < 512 ? size : 512);
  (void)terrell::scene::percent_decode(s);
  (void)terrell::scene::resolve_uri(files, s);
  return 0;
}
