// Terrell pipeline: scene upload (see gpu_scene.h).
#include "renderer/pipeline/gpu_scene.h"

#include <atomic>
#include <cstring>

#include "renderer/pipeline/fence_budget.h"

namespace terrell::pipeline {

namespace {

// Attribute locations shared with the scene shader (scene_pass.cpp).
enum Attrib : GLuint { kPosition = 0, kNormal = 1, kTangent = 2, kUv0 = 3, kUv1 = 4, kColor = 5 };

bool needs_mipmaps(int min_filter) {
  return min_filter == GL_NEAREST_MIPMAP_NEAREST || min_filter == GL_LINEAR_MIPMAP_NEAREST ||
         min_filter == GL_NEAREST_MIPMAP_LINEAR || min_filter == GL_LINEAR_MIPMAP_LINEAR;
}

int valid_filter(int f, bool min) {
  switch (f) {
    case GL_NEAREST:
    case GL_LINEAR: return f;
    case GL_NEAREST_MIPMAP_NEAREST:
    case GL_LINEAR_MIPMAP_NEAREST:
    case GL_NEAREST_MIPMAP_LINEAR:
    case GL_LINEAR_MIPMAP_LINEAR: return min ? f : GL_LINEAR;
    default: return min ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR;
  }
}

int valid_wrap(int w) {
  return (w == GL_REPEAT || w == GL_CLAMP_TO_EDGE || w == GL_MIRRORED_REPEAT) ? w : GL_REPEAT;
}

gl::Texture make_image_texture(const gl::Api& gl, const scene::Image& image,
                               const scene::Sampler& sampler, bool srgb) {
  gl::Texture tex = gl::make_texture(gl);
  gl.BindTexture(GL_TEXTURE_2D, tex.id());
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // glTF images start at the top-left corner with v = 0, and rows are stored top to bottom:
  // uploading row 0 as GL's t = 0 makes glTF (u, v) the GL texture coordinates unchanged.
  gl.TexImage2D(GL_TEXTURE_2D, 0, srgb ? GL_SRGB8_ALPHA8 : GL_RGBA8, image.width, image.height, 0,
                GL_RGBA, GL_UNSIGNED_BYTE, image.rgba8.data());
  const int min_filter = valid_filter(sampler.min_filter, true);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, min_filter);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, valid_filter(sampler.mag_filter, false));
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, valid_wrap(sampler.wrap_s));
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, valid_wrap(sampler.wrap_t));
  if (needs_mipmaps(min_filter)) gl.GenerateMipmap(GL_TEXTURE_2D);
  return tex;
}

template <class T>
void append_block(std::vector<std::uint8_t>& out, const std::vector<T>& v) {
  const std::size_t at = out.size();
  out.resize(at + v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(out.data() + at, v.data(), v.size() * sizeof(T));
}

}  // namespace

Result<std::vector<GpuMesh>> upload_meshes(const gl::Api& gl,
                                           const std::vector<scene::Mesh>& meshes,
                                           std::size_t* bytes) {
  std::vector<GpuMesh> out(meshes.size());
  std::vector<std::uint8_t> block;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    for (const scene::Primitive& p : meshes[m].primitives) {
      if (p.positions.empty()) continue;
      GpuPrimitive g;
      const std::size_t n = p.positions.size();
      g.mode = static_cast<GLenum>(p.mode);
      g.material = p.material;
      g.bounds_min = g.bounds_max = p.positions.front();
      for (const glm::vec3& q : p.positions) {
        g.bounds_min = glm::min(g.bounds_min, q);
        g.bounds_max = glm::max(g.bounds_max, q);
      }
      g.has_normals = p.normals.size() == n;
      g.has_tangents = p.tangents.size() == n;
      g.has_uv0 = p.texcoords0.size() == n;
      g.has_uv1 = p.texcoords1.size() == n;
      g.has_colors = p.colors0.size() == n;
      block.clear();
      const std::size_t off_pos = block.size();
      append_block(block, p.positions);
      const std::size_t off_nrm = block.size();
      if (g.has_normals) append_block(block, p.normals);
      const std::size_t off_tan = block.size();
      if (g.has_tangents) append_block(block, p.tangents);
      const std::size_t off_uv0 = block.size();
      if (g.has_uv0) append_block(block, p.texcoords0);
      const std::size_t off_uv1 = block.size();
      if (g.has_uv1) append_block(block, p.texcoords1);
      const std::size_t off_col = block.size();
      if (g.has_colors) append_block(block, p.colors0);

      g.vao = gl::make_vertex_array(gl);
      gl.BindVertexArray(g.vao.id());
      g.vertices = gl::make_buffer(gl);
      gl.BindBuffer(GL_ARRAY_BUFFER, g.vertices.id());
      gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(block.size()), block.data(),
                    GL_STATIC_DRAW);
      *bytes += block.size();
      auto attrib = [&](GLuint loc, GLint comps, std::size_t offset, bool present) {
        if (!present) {
          gl.DisableVertexAttribArray(loc);
          return;
        }
        gl.EnableVertexAttribArray(loc);
        gl.VertexAttribPointer(loc, comps, GL_FLOAT, GL_FALSE, 0,
                               reinterpret_cast<const void*>(static_cast<std::uintptr_t>(offset)));
      };
      attrib(kPosition, 3, off_pos, true);
      attrib(kNormal, 3, off_nrm, g.has_normals);
      attrib(kTangent, 4, off_tan, g.has_tangents);
      attrib(kUv0, 2, off_uv0, g.has_uv0);
      attrib(kUv1, 2, off_uv1, g.has_uv1);
      attrib(kColor, 4, off_col, g.has_colors);
      if (!p.indices.empty()) {
        g.indexed = true;
        g.count = static_cast<GLsizei>(p.indices.size());
        g.indices = gl::make_buffer(gl);
        gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.indices.id());
        gl.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                      static_cast<GLsizeiptr>(p.indices.size() * sizeof(std::uint32_t)),
                      p.indices.data(), GL_STATIC_DRAW);
        *bytes += p.indices.size() * sizeof(std::uint32_t);
      } else {
        g.count = static_cast<GLsizei>(n);
      }
      g.primitives = primitive_count(g.mode, g.count);
      gl.BindVertexArray(0);
      out[m].primitives.push_back(std::move(g));
    }
  }
  gl.BindBuffer(GL_ARRAY_BUFFER, 0);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  if (auto st = gl::check_errors(gl, "mesh upload"); !st) return st.error();
  return out;
}

Result<GpuScene> upload_scene(const gl::Api& gl, const scene::Scene& scene) {
  GpuScene gpu;
  static std::atomic<std::uint64_t> next_id{1};
  gpu.id = next_id.fetch_add(1);
  gpu.scene = &scene;
  gpu.white = gl::make_texture(gl);
  const std::uint8_t white[4] = {255, 255, 255, 255};
  gl.BindTexture(GL_TEXTURE_2D, gpu.white.id());
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 1, 1, 0, GL_RGBA, GL_UNSIGNED_BYTE, white);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);

  // Which textures are used as sRGB (base colour, emissive) and which as linear data.
  std::vector<bool> want_srgb(scene.textures.size(), false),
      want_linear(scene.textures.size(), false);
  auto mark = [&](const scene::TextureRef& ref, bool srgb) {
    if (ref.texture < 0 || static_cast<std::size_t>(ref.texture) >= scene.textures.size()) return;
    (srgb ? want_srgb : want_linear)[static_cast<std::size_t>(ref.texture)] = true;
  };
  for (const auto& m : scene.materials) {
    mark(m.base_color_texture, true);
    mark(m.emissive_texture, true);
    mark(m.metallic_roughness_texture, false);
    mark(m.normal_texture, false);
    mark(m.occlusion_texture, false);
  }
  gpu.textures.resize(scene.textures.size());
  for (std::size_t i = 0; i < scene.textures.size(); ++i) {
    const scene::Texture& t = scene.textures[i];
    if (t.image < 0 || static_cast<std::size_t>(t.image) >= scene.images.size()) continue;
    const scene::Image& image = scene.images[static_cast<std::size_t>(t.image)];
    if (image.width <= 0 || image.height <= 0 ||
        image.rgba8.size() != static_cast<std::size_t>(image.width) * image.height * 4) {
      continue;
    }
    const scene::Sampler sampler =
        (t.sampler >= 0 && static_cast<std::size_t>(t.sampler) < scene.samplers.size())
            ? scene.samplers[static_cast<std::size_t>(t.sampler)]
            : scene::Sampler{};
    if (want_srgb[i]) gpu.textures[i].srgb = make_image_texture(gl, image, sampler, true);
    if (want_linear[i]) gpu.textures[i].linear = make_image_texture(gl, image, sampler, false);
    gpu.gpu_bytes +=
        image.rgba8.size() * ((want_srgb[i] ? 1 : 0) + (want_linear[i] ? 1 : 0)) * 4 / 3;
  }

  auto meshes = upload_meshes(gl, scene.meshes, &gpu.gpu_bytes);
  if (!meshes) return meshes.error();
  gpu.meshes = std::move(*meshes);
  gl.BindBuffer(GL_ARRAY_BUFFER, 0);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  if (auto st = gl::check_errors(gl, "scene upload"); !st) return st.error();
  return gpu;
}

}  // namespace terrell::pipeline
