// Terrell pipeline: the face pass (see face_pass.h).
#include "renderer/pipeline/face_pass.h"
#include "renderer/core/clock.h"

#include <algorithm>

#include <glm/gtc/matrix_transform.hpp>

namespace terrell::pipeline {

Status FacePass::allocate_atlas(const FaceDraw& d, AtlasLookupPass& lookup) {
  const gl::Api& g = d.gl;
  const physics::FaceAtlas& atlas = *d.plan.atlas;
  const GLenum work_format = gl_format(d.plan.work_format);
  const int limit = d.plan.limit;
  const int w = std::max(1, atlas.width), h = std::max(1, atlas.height);
  // The texture's size is the plan's rounded up to steps of 256 texels (clamped to the limit):
  // a moving view reallocates only when it crosses a step, and the size is a function of this
  // frame alone. (A texture kept from a larger frame would change the lookup's normalised
  // texture coordinates, and with their rounding a pixel here and there by one step of 8 bits:
  // the same request would not always give the same bytes.)
  auto capacity = [limit](int n) { return std::min(limit, (n + 255) / 256 * 256); };
  const bool reallocate = !atlas_texture_ || atlas_w_ != capacity(w) || atlas_h_ != capacity(h) ||
                          atlas_format_ != work_format;
  if (reallocate) {
    atlas_texture_ = gl::make_texture(g);
    atlas_w_ = capacity(w);
    atlas_h_ = capacity(h);
    allocate_texture(g, GL_TEXTURE_2D, atlas_texture_.id(), work_format, atlas_w_, atlas_h_);
    atlas_format_ = work_format;
  }
  // The per-pixel lookup's table follows the plan and the texture's size.
  if (lookup_version_ != d.plan.atlas_version || reallocate) {
    lookup.set_tiles(g, atlas, atlas_w_, atlas_h_);
    lookup_version_ = d.plan.atlas_version;
  }
  if (d.settings.transfer == FaceTransfer::direct) {
    if (!direct_fbo_) direct_fbo_ = gl::make_framebuffer(g);
    ensure_depth(g, atlas_depth_, atlas_depth_w_, atlas_depth_h_, atlas_w_, atlas_h_, true);
    if (auto st = attach(g, direct_fbo_, GL_TEXTURE_2D, atlas_texture_.id(), atlas_depth_,
                         "face atlas framebuffer");
        !st) {
      return st;
    }
  } else {
    if (auto st = make_target(g, back_buffer_, atlas_w_, atlas_h_, work_format, true); !st) {
      return st;
    }
    g.BindFramebuffer(GL_FRAMEBUFFER, back_buffer_.fbo.id());
  }
  return gl::check_errors(g, "face atlas allocation");
}

// Renders each seen tile of each face into its place in the atlas texture (directly, or
// through the back buffer and one copy).
Status FacePass::render_atlas(const FaceDraw& d, AtlasLookupPass& lookup, Frame* frame) {
  if (auto st = allocate_atlas(d, lookup); !st) return st;
  const gl::Api& g = d.gl;
  const physics::FaceAtlas& atlas = *d.plan.atlas;
  const int w = std::max(1, atlas.width), h = std::max(1, atlas.height);
  const glm::vec4 clear = d.plan.clear;
  auto t0 = Clock::now();
  // One clear for the whole atlas, then each tile through its own off-axis frustum: the tile's
  // face-plane extent grown by the gutter, onto its rectangle.
  g.Viewport(0, 0, w, h);
  g.Enable(GL_SCISSOR_TEST);
  g.Scissor(0, 0, w, h);
  g.ClearColor(clear.r, clear.g, clear.b, clear.a);
  g.ClearDepth(1.0);
  g.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  g.Disable(GL_SCISSOR_TEST);
  SceneCamera cam;
  cam.motion = &d.settings.motion;
  cam.moving_meshes = d.moving_meshes;
  cam.eye = glm::vec3(d.view.position);
  const double near = static_cast<double>(d.depth.x), far = static_cast<double>(d.depth.y);
  const int gut = atlas.gutter;
  std::array<bool, physics::kFaceCount> seen{};
  for (const physics::AtlasTile& t : atlas.tiles) {
    const double gs = gut * (t.s1 - t.s0) / t.width, gt = gut * (t.t1 - t.t0) / t.height;
    cam.projection = glm::mat4(glm::frustum((t.s0 - gs) * near, (t.s1 + gs) * near,
                                            (t.t0 - gt) * near, (t.t1 + gt) * near, near, far));
    cam.view = glm::mat4(physics::face_view_matrix(t.face, d.view.position));
    const glm::ivec4 rect(t.x, t.y, t.width + 2 * gut, t.height + 2 * gut);
    cam.scissor = rect;
    g.Viewport(rect.x, rect.y, rect.z, rect.w);
    if (auto st = d.scene_pass.draw(g, d.scene, cam, nullptr, &d.budget); !st) {
      g.Disable(GL_SCISSOR_TEST);
      return st;
    }
    seen[static_cast<std::size_t>(t.face)] = true;
  }
  g.Disable(GL_SCISSOR_TEST);
  g.Finish();
  frame->timings.faces_render += ms_since(t0);
  if (d.settings.transfer != FaceTransfer::direct) {
    t0 = Clock::now();
    g.BindFramebuffer(GL_READ_FRAMEBUFFER, back_buffer_.fbo.id());
    g.ReadBuffer(GL_COLOR_ATTACHMENT0);
    g.ActiveTexture(GL_TEXTURE0);
    g.BindTexture(GL_TEXTURE_2D, atlas_texture_.id());
    g.CopyTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 0, 0, w, h);
    g.BindTexture(GL_TEXTURE_2D, 0);
    g.Finish();
    frame->timings.faces_transfer += ms_since(t0);
  } else {
    g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
  }
  g.BindFramebuffer(GL_FRAMEBUFFER, 0);
  frame->face_size = std::max(atlas.width, atlas.height);
  frame->faces_rendered = static_cast<int>(std::count(seen.begin(), seen.end(), true));
  frame->texels_rendered = atlas.texels();
  frame->tiles_rendered = static_cast<int>(atlas.tiles.size());
  return gl::check_errors(g, "rendering the face atlas");
}

std::size_t FacePass::sky_bytes() const {
  // RGBA16F colour and a 32-bit depth texel (the copy path's back buffer is not counted here).
  return static_cast<std::size_t>(sky_w_) * static_cast<std::size_t>(sky_h_) * 8 +
         static_cast<std::size_t>(sky_depth_w_) * static_cast<std::size_t>(sky_depth_h_) * 4;
}

void FacePass::release_sky() {
  sky_texture_ = {};
  sky_depth_ = {};
  sky_fbo_ = {};
  sky_read_fbo_ = {};
  sky_w_ = sky_h_ = sky_depth_w_ = sky_depth_h_ = 0;
}

// SkyFrameTiles::repacked: the held tiles the frame keeps copied into a new texture at their
// new places (exact copies: same size, nearest), which then replaces the old one.
Status FacePass::repack_sky(const FaceDraw& d, const SkyFrameTiles& tiles) {
  const gl::Api& g = d.gl;
  gl::Texture fresh = gl::make_texture(g);
  allocate_texture(g, GL_TEXTURE_2D, fresh.id(), GL_RGBA16F, sky_w_, sky_h_);
  if (!tiles.moves.empty()) {
    if (!sky_read_fbo_) sky_read_fbo_ = gl::make_framebuffer(g);
    if (!sky_fbo_) sky_fbo_ = gl::make_framebuffer(g);
    g.BindFramebuffer(GL_READ_FRAMEBUFFER, sky_read_fbo_.id());
    g.FramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                           sky_texture_.id(), 0);
    g.ReadBuffer(GL_COLOR_ATTACHMENT0);
    g.BindFramebuffer(GL_DRAW_FRAMEBUFFER, sky_fbo_.id());
    g.FramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, fresh.id(), 0);
    g.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, 0);
    g.Disable(GL_SCISSOR_TEST);
    for (const SkyMove& m : tiles.moves) {
      g.BlitFramebuffer(m.from_x, m.from_y, m.from_x + m.edge, m.from_y + m.edge, m.to_x, m.to_y,
                        m.to_x + m.edge, m.to_y + m.edge, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    g.FramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
    g.FramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
    g.BindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  sky_texture_ = std::move(fresh);
  return gl::check_errors(g, "repacking the sky tiles");
}

Status FacePass::allocate_sky(const FaceDraw& d, const SkyLayout& layout) {
  const gl::Api& g = d.gl;
  const int w = layout.width(), h = layout.height();
  if (!sky_texture_ || sky_w_ != w || sky_h_ != h) {
    sky_texture_ = gl::make_texture(g);
    allocate_texture(g, GL_TEXTURE_2D, sky_texture_.id(), GL_RGBA16F, w, h);
    sky_w_ = w;
    sky_h_ = h;
  }
  if (d.settings.transfer == FaceTransfer::direct) {
    if (!sky_fbo_) sky_fbo_ = gl::make_framebuffer(g);
    ensure_depth(g, sky_depth_, sky_depth_w_, sky_depth_h_, w, h, true);
    return attach(g, sky_fbo_, GL_TEXTURE_2D, sky_texture_.id(), sky_depth_,
                  "sky texture framebuffer");
  }
  if (auto st = make_target(g, back_buffer_, w, h, GL_RGBA16F, true); !st) return st;
  g.BindFramebuffer(GL_FRAMEBUFFER, back_buffer_.fbo.id());
  return gl::check_errors(g, "sky texture allocation");
}

Status FacePass::render_sky(const FaceDraw& d, const SkyLayout& layout, const SkyFrameTiles& tiles,
                            AtlasLookupPass& lookup, Frame* frame) {
  const auto t_repack = Clock::now();
  if (tiles.repacked && sky_texture_ && sky_w_ == layout.width() && sky_h_ == layout.height()) {
    if (auto st = repack_sky(d, tiles); !st) return st;
    d.gl.Finish();
    frame->timings.faces_transfer += ms_since(t_repack);
  }
  if (auto st = allocate_sky(d, layout); !st) return st;
  const gl::Api& g = d.gl;
  const physics::FaceAtlas& atlas = tiles.atlas;
  const glm::vec4 clear = d.plan.clear;
  const int gut = atlas.gutter;
  const double near = static_cast<double>(d.depth.x), far = static_cast<double>(d.depth.y);
  auto t0 = Clock::now();
  SceneCamera cam;
  cam.motion = &d.settings.motion;
  cam.moving_meshes = d.moving_meshes;
  cam.eye = glm::vec3(d.view.position);
  Status drawn;
  for (std::size_t k : tiles.render) {
    const physics::AtlasTile& t = atlas.tiles[k];
    const glm::ivec4 rect(t.x, t.y, t.width + 2 * gut, t.height + 2 * gut);
    // Each slot cleared on its own: the texture holds other frames' tiles around it.
    g.Viewport(rect.x, rect.y, rect.z, rect.w);
    g.Enable(GL_SCISSOR_TEST);
    g.Scissor(rect.x, rect.y, rect.z, rect.w);
    g.ClearColor(clear.r, clear.g, clear.b, clear.a);
    g.ClearDepth(1.0);
    g.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const double gs = gut * (t.s1 - t.s0) / t.width, gt = gut * (t.t1 - t.t0) / t.height;
    cam.projection = glm::mat4(glm::frustum((t.s0 - gs) * near, (t.s1 + gs) * near,
                                            (t.t0 - gt) * near, (t.t1 + gt) * near, near, far));
    cam.view = glm::mat4(physics::face_view_matrix(t.face, d.view.position));
    cam.scissor = rect;
    drawn = d.scene_pass.draw(g, d.scene, cam, nullptr, &d.budget);
    if (!drawn) break;
    frame->texels_rendered += static_cast<long long>(rect.z) * rect.w;
  }
  g.Disable(GL_SCISSOR_TEST);
  if (!drawn) return drawn;
  g.Finish();
  frame->timings.faces_render += ms_since(t0);
  if (d.settings.transfer != FaceTransfer::direct && !tiles.render.empty()) {
    t0 = Clock::now();
    g.BindFramebuffer(GL_READ_FRAMEBUFFER, back_buffer_.fbo.id());
    g.ReadBuffer(GL_COLOR_ATTACHMENT0);
    g.ActiveTexture(GL_TEXTURE0);
    g.BindTexture(GL_TEXTURE_2D, sky_texture_.id());
    for (std::size_t k : tiles.render) {
      const physics::AtlasTile& t = atlas.tiles[k];
      const int e = t.width + 2 * gut;
      g.CopyTexSubImage2D(GL_TEXTURE_2D, 0, t.x, t.y, t.x, t.y, e, e);
    }
    g.BindTexture(GL_TEXTURE_2D, 0);
    g.Finish();
    frame->timings.faces_transfer += ms_since(t0);
  }
  g.BindFramebuffer(GL_FRAMEBUFFER, 0);
  lookup.set_tiles(g, atlas, sky_w_, sky_h_);
  lookup_version_ = 0;  // the atlas path's table is gone
  std::array<bool, physics::kFaceCount> seen{};
  for (const physics::AtlasTile& t : atlas.tiles) seen[static_cast<std::size_t>(t.face)] = true;
  frame->face_size = std::max(sky_w_, sky_h_);
  frame->faces_rendered = static_cast<int>(std::count(seen.begin(), seen.end(), true));
  frame->tiles_rendered = static_cast<int>(tiles.render.size());
  frame->tiles_reused = tiles.reused;
  frame->sky_cached = true;
  return gl::check_errors(g, "rendering the sky tiles");
}

Status FacePass::allocate_faces(const FaceDraw& d) {
  const gl::Api& gl = d.gl;
  const FramePlan& p = d.plan;
  const GLenum work_format = gl_format(p.work_format);
  const int face = p.face_edge;
  const bool direct = d.settings.transfer == FaceTransfer::direct;
  if (direct) {
    if (!direct_fbo_) direct_fbo_ = gl::make_framebuffer(gl);
    ensure_depth(gl, direct_depth_, direct_depth_w_, direct_depth_h_, face, face, false);
  }
  // The back buffer: for the copy path, and for cube faces rendered below the cube's size
  // (magnified by a blit even when rendering directly).
  if (!direct || p.cube) {
    if (auto st = make_target(gl, back_buffer_, face, face, work_format, true); !st) return st;
  }
  if (p.cube) {
    if (!rest_cube_ || rest_cube_size_ != face || rest_cube_format_ != work_format) {
      rest_cube_ = gl::make_texture(gl);
      allocate_texture(gl, GL_TEXTURE_CUBE_MAP, rest_cube_.id(), work_format, face, face);
      rest_cube_size_ = face;
      rest_cube_format_ = work_format;
    }
  } else {
    for (std::size_t f = 0; f < face_textures_.size(); ++f) {
      if (face_textures_[f] && face_texture_sizes_[f] == p.face_sizes[f] &&
          face_texture_format_ == work_format) {
        continue;
      }
      face_textures_[f] = gl::make_texture(gl);
      allocate_texture(gl, GL_TEXTURE_2D, face_textures_[f].id(), work_format, p.face_sizes[f],
                       p.face_sizes[f]);
      face_texture_sizes_[f] = p.face_sizes[f];
    }
    face_texture_format_ = work_format;
  }
  return gl::check_errors(gl, "face texture allocation");
}

Status FacePass::render_faces(const FaceDraw& d, Frame* frame) {
  frame->face_size = d.plan.face_edge;
  frame->face_sizes = d.plan.face_sizes;
  if (auto st = allocate_faces(d); !st) return st;
  for (int f = 0; f < physics::kFaceCount; ++f) {
    if (auto st = render_face(d, f, frame); !st) return st;
  }
  const gl::Api& gl = d.gl;
  if (d.settings.transfer == FaceTransfer::direct) {
    gl.BindFramebuffer(GL_FRAMEBUFFER, direct_fbo_.id());
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  if (d.plan.cube) finish_cube(d, frame);
  return {};
}

// One face: its planned rectangle rendered (background, then the scene) and transferred.
Status FacePass::render_face(const FaceDraw& d, int f, Frame* frame) {
  const gl::Api& gl = d.gl;
  const FramePlan& p = d.plan;
  const auto fi = static_cast<std::size_t>(f);
  const glm::ivec4 rect = p.rects[fi];
  if (rect.z <= 0 || rect.w <= 0) return {};  // no output pixel needs this face
  ++frame->faces_rendered;
  frame->texels_rendered += static_cast<long long>(rect.z) * rect.w;
  auto t0 = Clock::now();
  // Direct rendering draws into the face texture itself; a cube face rendered below the cube's
  // size goes through the back buffer and a magnifying blit instead.
  const int scale = p.face_sizes[fi] / p.render_sizes[fi];
  const bool direct_face = d.settings.transfer == FaceTransfer::direct && scale == 1;
  const int size = p.render_sizes[fi];
  const GLenum face_target =
      p.cube ? static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f) : GL_TEXTURE_2D;
  const GLuint face_texture = p.cube ? rest_cube_.id() : face_textures_[fi].id();
  if (direct_face) {
    if (auto st = attach(gl, direct_fbo_, face_target, face_texture, direct_depth_,
                         "face texture framebuffer");
        !st) {
      return st;
    }
  } else {
    gl.BindFramebuffer(GL_FRAMEBUFFER, back_buffer_.fbo.id());
  }
  gl.Viewport(0, 0, size, size);
  // glClear ignores the viewport: scissor it to the face's needed rectangle
  // (docs/design/renderer.md, "Headless GL facts").
  gl.Enable(GL_SCISSOR_TEST);
  gl.Scissor(rect.x, rect.y, rect.z, rect.w);
  const SkyCamera face_cam{physics::face_orientation(f), 1.5707963267948966, size, size};
  if (auto st =
          d.background.draw(gl, d.sky, d.settings.background, face_cam, glm::dvec3(0.0), p.clear);
      !st) {
    gl.Disable(GL_SCISSOR_TEST);
    return st;
  }
  SceneCamera cam;
  cam.motion = &d.settings.motion;
  cam.moving_meshes = d.moving_meshes;
  cam.projection = glm::perspective(glm::radians(90.0f), 1.0f, d.depth.x, d.depth.y);
  cam.eye = glm::vec3(d.view.position);
  cam.view = glm::mat4(physics::face_view_matrix(f, d.view.position));
  cam.scissor = rect;
  const Status drawn = d.scene_pass.draw(gl, d.scene, cam, nullptr, &d.budget);
  gl.Disable(GL_SCISSOR_TEST);
  if (!drawn) return drawn;
  gl.Finish();
  frame->timings.faces_render += ms_since(t0);

  if (direct_face) return {};
  t0 = Clock::now();
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, back_buffer_.fbo.id());
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  if (scale == 1) {
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(p.cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D, face_texture);
    gl.CopyTexSubImage2D(face_target, 0, rect.x, rect.y, rect.x, rect.y, rect.z, rect.w);
    gl.BindTexture(p.cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D, 0);
  } else {
    // A face rendered below the cube's size: magnified into it (bilinear).
    if (!direct_fbo_) direct_fbo_ = gl::make_framebuffer(gl);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, direct_fbo_.id());
    gl.FramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, face_target, face_texture,
                            0);
    gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, 0);
    const glm::ivec4 dst = rect * scale;
    gl.BlitFramebuffer(rect.x, rect.y, rect.x + rect.z, rect.y + rect.w, dst.x, dst.y,
                       dst.x + dst.z, dst.y + dst.w, GL_COLOR_BUFFER_BIT, GL_LINEAR);
    gl.FramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  }
  gl.Finish();
  frame->timings.faces_transfer += ms_since(t0);
  return {};
}

// Method exact minifies the faces ahead (solid angle shrinks by D^2): trilinear mipmaps.
// Method cubemap samples like sphere: bilinear, no mipmaps.
void FacePass::finish_cube(const FaceDraw& d, Frame* frame) {
  const gl::Api& gl = d.gl;
  const auto t0 = Clock::now();
  gl.BindTexture(GL_TEXTURE_CUBE_MAP, rest_cube_.id());
  if (d.plan.method == Method::exact) {
    gl.GenerateMipmap(GL_TEXTURE_CUBE_MAP);
    gl.TexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  } else {
    gl.TexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  }
  gl.BindTexture(GL_TEXTURE_CUBE_MAP, 0);
  gl.Enable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
  gl.Finish();
  frame->timings.faces_transfer += ms_since(t0);
}

}  // namespace terrell::pipeline
