// Terrell pipeline: a scene::Scene uploaded to one GL context (buffers, vertex arrays,
// textures). Made once per (context, scene) and reused for every frame; move-only.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/gl/objects.h"
#include "renderer/scene/scene.h"

namespace terrell::pipeline {

struct GpuPrimitive {
  gl::VertexArray vao;
  gl::Buffer vertices;  // interleaved-free: one buffer, attribute blocks one after another
  gl::Buffer indices;
  GLenum mode = GL_TRIANGLES;
  GLsizei count = 0;    // indices (indexed) or vertices (non-indexed)
  long primitives = 0;  // triangles (lines, points) one draw makes: primitive_count(mode, count)
  bool indexed = false;
  bool has_normals = false, has_tangents = false, has_uv0 = false, has_uv1 = false,
       has_colors = false;
  int material = -1;
  glm::vec3 bounds_min{0.0f}, bounds_max{0.0f};  // object-space box of the positions (culling)
};

struct GpuMesh {
  std::vector<GpuPrimitive> primitives;
};

// One GL texture per (scene texture, colour space): base colour and emissive are sRGB.
struct GpuTexture {
  gl::Texture linear;
  gl::Texture srgb;
};

struct GpuScene {
  const scene::Scene* scene = nullptr;  // the CPU data (materials, instances, lights); not owned
  std::vector<GpuMesh> meshes;
  std::vector<GpuTexture> textures;
  gl::Texture white;  // 1x1 white, bound where a material has no texture
  std::size_t gpu_bytes = 0;
  std::uint64_t id = 0;  // unique per upload in this process (caches key on it)
};

// Uploads meshes alone (buffers and vertex arrays); adds their size to *bytes.
Result<std::vector<GpuMesh>> upload_meshes(const gl::Api& gl,
                                           const std::vector<scene::Mesh>& meshes,
                                           std::size_t* bytes);

// Uploads every mesh and texture. The Scene must outlive the GpuScene.
Result<GpuScene> upload_scene(const gl::Api& gl, const scene::Scene& scene);

}  // namespace terrell::pipeline
