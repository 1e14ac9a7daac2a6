// Terrell pipeline: the face pass, the paper's steps 1 and 2. The static scene is rendered
// normally with 90-degree cameras at the eye into the rest-frame faces, each face (or each seen
// tile of the face atlas) only where output pixels sample it, and each reaches its texture
// either directly (rendered into it) or through the back buffer and a copy
// (glCopyTexSubImage2D, the paper's). Methods cubemap and exact get one cube map; faces
// rendered below the cube's size are magnified into it by a blit.
#pragma once

#include <array>
#include <cstdint>

#include <glm/glm.hpp>

#include "renderer/core/result.h"
#include "renderer/gl/objects.h"
#include "renderer/physics/cube.h"
#include "renderer/pipeline/atlas_pass.h"
#include "renderer/pipeline/background_pass.h"
#include "renderer/pipeline/fence_budget.h"
#include "renderer/pipeline/frame.h"
#include "renderer/pipeline/frame_plan.h"
#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/render_target.h"
#include "renderer/pipeline/scene_pass.h"
#include "renderer/pipeline/sky_cache.h"
#include "renderer/pipeline/sky_pass.h"

namespace terrell::pipeline {

// What one frame's face rendering draws with.
struct FaceDraw {
  const gl::Api& gl;
  const GpuScene& scene;
  const View& view;
  const RenderSettings& settings;
  const FramePlan& plan;
  glm::vec2 depth;  // near, far
  ScenePass& scene_pass;
  FenceBudget& budget;
  BackgroundPass& background;
  const SkyPass& sky;
  const std::vector<GpuMesh>* moving_meshes = nullptr;  // SceneCamera::moving_meshes
};

class FacePass {
 public:
  // Path atlas: renders each planned tile into its place in the atlas texture and hands the
  // plan to `lookup` when the plan or the texture changed. Fills the frame's face statistics
  // and its faces_render / faces_transfer times.
  Status render_atlas(const FaceDraw& d, AtlasLookupPass& lookup, Frame* frame);
  // Path faces: renders each face's planned rectangle into its texture (or cube face).
  Status render_faces(const FaceDraw& d, Frame* frame);
  // Path atlas on the sky grid (FramePlan::sky): renders the tiles `tiles.render` names into
  // their slots of the sky texture (kept between frames, `layout`'s size, linear half float),
  // each cleared first, and hands the frame's placed tiles to `lookup`; the other tiles are
  // held from earlier frames. Fills the frame's tile counts and face times.
  Status render_sky(const FaceDraw& d, const SkyLayout& layout, const SkyFrameTiles& tiles,
                    AtlasLookupPass& lookup, Frame* frame);
  GLuint sky_texture() const { return sky_texture_.id(); }
  void release_sky();  // frees the sky texture and its depth buffer
  // The sky texture's and its depth buffer's bytes (0 before the first frame on the grid).
  std::size_t sky_bytes() const;

  GLuint atlas_texture() const { return atlas_texture_.id(); }
  int atlas_width() const { return atlas_w_; }
  int atlas_height() const { return atlas_h_; }
  GLuint face_texture(int f) const { return face_textures_[static_cast<std::size_t>(f)].id(); }
  GLuint rest_cube() const { return rest_cube_.id(); }

 private:
  Status allocate_atlas(const FaceDraw& d, AtlasLookupPass& lookup);
  Status allocate_faces(const FaceDraw& d);
  Status render_face(const FaceDraw& d, int f, Frame* frame);
  void finish_cube(const FaceDraw& d, Frame* frame);

  Target back_buffer_;  // the copy path's back buffer (and cube faces rendered smaller)
  std::array<gl::Texture, physics::kFaceCount> face_textures_;
  std::array<int, physics::kFaceCount> face_texture_sizes_{};
  GLenum face_texture_format_ = 0;
  gl::Texture rest_cube_;  // methods cubemap and exact: the six faces as one cube map
  int rest_cube_size_ = 0;
  GLenum rest_cube_format_ = 0;
  // FaceTransfer::direct: a framebuffer the face textures are attached to, with a depth buffer
  // as large as the largest face.
  gl::Framebuffer direct_fbo_;
  gl::Renderbuffer direct_depth_;
  int direct_depth_w_ = 0, direct_depth_h_ = 0;
  // Path atlas: its texture and depth buffer, reallocated only when the plan outgrows them or
  // is far smaller, and the plan version the lookup pass holds.
  gl::Texture atlas_texture_;
  int atlas_w_ = 0, atlas_h_ = 0;
  GLenum atlas_format_ = 0;
  gl::Renderbuffer atlas_depth_;
  int atlas_depth_w_ = 0, atlas_depth_h_ = 0;
  std::uint64_t lookup_version_ = 0;
  // The sky grid: its texture, depth buffer and framebuffer.
  gl::Texture sky_texture_;
  int sky_w_ = 0, sky_h_ = 0;
  gl::Renderbuffer sky_depth_;
  int sky_depth_w_ = 0, sky_depth_h_ = 0;
  gl::Framebuffer sky_fbo_;
  gl::Framebuffer sky_read_fbo_;  // repacking: the old texture, read

  Status allocate_sky(const FaceDraw& d, const SkyLayout& layout);
  Status repack_sky(const FaceDraw& d, const SkyFrameTiles& tiles);
};

}  // namespace terrell::pipeline
