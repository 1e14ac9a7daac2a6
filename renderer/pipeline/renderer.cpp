// Terrell pipeline: methods sphere and plain (see renderer.h).
#include "renderer/pipeline/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "renderer/physics/camera.h"
#include "renderer/physics/cube.h"

namespace terrell::pipeline {

Result<Method> parse_method(const std::string& name) {
  if (name == "sphere") return Method::sphere;
  if (name == "plain") return Method::plain;
  return make_error(ErrorCode::invalid_argument,
                    "method must be 'sphere' or 'plain' (got '" + name + "')", "render.method");
}

const char* to_string(Method method) { return method == Method::sphere ? "sphere" : "plain"; }

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// A colour + depth render target of one size and format.
struct Target {
  gl::Framebuffer fbo;
  gl::Renderbuffer color, depth;
  int width = 0, height = 0;
  GLenum format = 0;
};

Status make_target(const gl::Api& gl, Target& t, int width, int height, GLenum format) {
  if (t.fbo && t.width == width && t.height == height && t.format == format) return {};
  t = Target{};
  t.fbo = gl::make_framebuffer(gl);
  t.color = gl::make_renderbuffer(gl);
  t.depth = gl::make_renderbuffer(gl);
  gl.BindRenderbuffer(GL_RENDERBUFFER, t.color.id());
  gl.RenderbufferStorage(GL_RENDERBUFFER, format, width, height);
  gl.BindRenderbuffer(GL_RENDERBUFFER, t.depth.id());
  gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  gl.BindRenderbuffer(GL_RENDERBUFFER, 0);
  gl.BindFramebuffer(GL_FRAMEBUFFER, t.fbo.id());
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t.color.id());
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t.depth.id());
  const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    t = Target{};
    return make_error(ErrorCode::gl, "render target " + std::to_string(width) + "x" +
                                         std::to_string(height) + " is incomplete");
  }
  t.width = width;
  t.height = height;
  t.format = format;
  return gl::check_errors(gl, "render target allocation");
}

glm::mat4 to_mat4(const glm::dmat4& m) { return glm::mat4(m); }

// Whether two views share everything the face plans depend on (not the position).
bool same_plan_view(const View& a, const View& b) {
  return a.orientation == b.orientation && a.velocity == b.velocity && a.fov_y == b.fov_y &&
         a.width == b.width && a.height == b.height;
}

// A face footprint (u, v box) as a texel rectangle (x, y, width, height) of a size^2 face,
// grown by one probe cell and one texel (bilinear filtering) on every side.
glm::ivec4 footprint_rect(const physics::FaceFootprint& fp, int size) {
  const double pad = physics::kFootprintProbeCell;
  auto lo = [&](double u) {
    return std::clamp(static_cast<int>(std::floor((u - pad) * size)) - 1, 0, size);
  };
  auto hi = [&](double u) {
    return std::clamp(static_cast<int>(std::ceil((u + pad) * size)) + 1, 0, size);
  };
  const int x0 = lo(fp.u0), y0 = lo(fp.v0), x1 = hi(fp.u1), y1 = hi(fp.v1);
  return glm::ivec4(x0, y0, x1 - x0, y1 - y0);
}

const void* buffer_offset(std::size_t bytes) { return reinterpret_cast<const void*>(bytes); }

}  // namespace

struct Renderer::State {
  const gl::Api* gl = nullptr;
  int max_texture_size = 0;
  ScenePass scene_pass;
  Target face_target;    // the back buffer the six faces are rendered into
  Target output_target;  // the observer's picture
  std::array<gl::Texture, physics::kFaceCount> face_textures;
  std::array<int, physics::kFaceCount> face_texture_sizes{};
  GLenum face_texture_format = 0;
  std::array<int, physics::kFaceCount> planned_sizes{};
  bool sizes_valid = false;
  View sizes_view;  // the view planned_sizes were planned for
  double sizes_quality = 0.0;  // and their texels per pixel
  std::array<physics::FaceFootprint, physics::kFaceCount> footprints{};
  bool footprints_valid = false;
  View footprints_view;
  // FaceTransfer::direct: a framebuffer the face textures are attached to, with a depth
  // buffer as large as the largest face.
  gl::Framebuffer direct_fbo;
  gl::Renderbuffer direct_depth;
  int direct_depth_size = 0;
  // SphereArrays::buffers: the sphere's vertices (positions, then texcoords) and indices.
  gl::Buffer sphere_vertices, sphere_indices;
  bool sphere_buffers_valid = false;
  // Read-back scratch, reused between frames.
  std::vector<std::uint8_t> raw8;
  std::vector<float> rawf;
  physics::SphereMesh sphere;
  bool sphere_valid = false;
  bool sphere_adaptive = false;
  View sphere_view;  // the view an adaptive sphere was planned for
};

Renderer::Renderer() : s_(std::make_unique<State>()) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;

const physics::SphereMesh& Renderer::sphere() const { return s_->sphere; }

Result<Renderer> Renderer::create(const context::Context& context) {
  Renderer r;
  r.s_->gl = &context.gl();
  r.s_->max_texture_size = context.info().max_texture_size;
  auto pass = ScenePass::create(context.gl());
  if (!pass) return pass.error();
  r.s_->scene_pass = std::move(*pass);
  return r;
}

Result<Frame> Renderer::render(const GpuScene& gpu, const View& view, const RenderSettings& settings) {
  const gl::Api& gl = *s_->gl;
  State& s = *s_;
  const auto t_start = Clock::now();
  Frame frame;
  frame.width = view.width;
  frame.height = view.height;
  frame.is_float = settings.linear_float;
  const GLenum color_format = settings.linear_float ? GL_RGBA16F : GL_SRGB8_ALPHA8;
  const glm::vec3 eye(view.position);
  const glm::vec2 depth = depth_range_for(gpu.scene->bounds, eye);
  const glm::vec3 sky = gpu.scene->background;
  const double aspect = static_cast<double>(view.width) / view.height;

  // Linear shading results are stored sRGB-encoded in 8-bit targets (or as half floats).
  gl.Enable(GL_FRAMEBUFFER_SRGB);
  if (auto st = make_target(gl, s.output_target, view.width, view.height, color_format); !st) {
    return st.error();
  }

  if (settings.method == Method::plain) {
    const auto t0 = Clock::now();
    gl.BindFramebuffer(GL_FRAMEBUFFER, s.output_target.fbo.id());
    gl.Viewport(0, 0, view.width, view.height);
    gl.Disable(GL_SCISSOR_TEST);
    gl.ClearColor(sky.r, sky.g, sky.b, 1.0f);
    gl.ClearDepth(1.0);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    SceneCamera cam;
    const glm::dmat4 world_from_camera =
        glm::translate(glm::dmat4(1.0), view.position) * glm::mat4_cast(view.orientation);
    cam.view = to_mat4(glm::inverse(world_from_camera));
    cam.projection = glm::perspective(static_cast<float>(view.fov_y), static_cast<float>(aspect),
                                      depth.x, depth.y);
    cam.eye = eye;
    s.scene_pass.draw(gl, gpu, cam);
    gl.Finish();
    frame.timings.faces_render = ms_since(t0);
  } else {
    physics::PerspectiveView pv;
    pv.orientation = view.orientation;
    pv.fov_y = view.fov_y;
    pv.width = view.width;
    pv.height = view.height;
    const int limit = std::min(kMaxFaceSize, s.max_texture_size > 0 ? s.max_texture_size : kMaxFaceSize);
    if (settings.face_size < 0 || settings.face_size > limit) {
      return make_error(ErrorCode::invalid_argument,
                        "face_size must be in [1, " + std::to_string(limit) + "] (got " +
                            std::to_string(settings.face_size) + ")",
                        "render.face_size");
    }
    // Uniform faces (the paper's) when a size is given, else each face's size from the 1/D
    // rule for this view (physics::plan_face_sizes), cached with the view.
    std::array<int, physics::kFaceCount> sizes{};
    if (settings.face_size > 0) {
      sizes.fill(settings.face_size);
    } else {
      const bool same = s.sizes_valid && same_plan_view(s.sizes_view, view) &&
                        s.sizes_quality == settings.face_texels_per_pixel;
      if (!same) {
        if (!(settings.face_texels_per_pixel > 0.0 && settings.face_texels_per_pixel <= 16.0)) {
          return make_error(ErrorCode::invalid_argument, "face_texels_per_pixel must be in (0, 16]",
                            "render.face_texels_per_pixel");
        }
        s.planned_sizes =
            physics::plan_face_sizes(view.velocity, pv, settings.face_texels_per_pixel, 32, limit);
        s.sizes_view = view;
        s.sizes_quality = settings.face_texels_per_pixel;
        s.sizes_valid = true;
      }
      sizes = s.planned_sizes;
    }
    const int face = *std::max_element(sizes.begin(), sizes.end());
    frame.face_size = face;
    frame.face_sizes = sizes;
    const bool direct = settings.transfer == FaceTransfer::direct;
    if (direct) {
      if (!s.direct_fbo) s.direct_fbo = gl::make_framebuffer(gl);
      if (!s.direct_depth || s.direct_depth_size < face) {
        s.direct_depth = gl::make_renderbuffer(gl);
        gl.BindRenderbuffer(GL_RENDERBUFFER, s.direct_depth.id());
        gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, face, face);
        gl.BindRenderbuffer(GL_RENDERBUFFER, 0);
        s.direct_depth_size = face;
      }
    } else if (auto st = make_target(gl, s.face_target, face, face, color_format); !st) {
      return st.error();
    }
    // Which texels of each face some output pixel samples (cached with the view).
    std::array<glm::ivec4, physics::kFaceCount> rects{};
    if (settings.footprint) {
      if (!s.footprints_valid || !same_plan_view(s.footprints_view, view)) {
        s.footprints = physics::plan_face_footprints(view.velocity, pv);
        s.footprints_view = view;
        s.footprints_valid = true;
      }
      for (std::size_t f = 0; f < rects.size(); ++f) {
        rects[f] = s.footprints[f].seen ? footprint_rect(s.footprints[f], sizes[f]) : glm::ivec4(0);
      }
    } else {
      for (std::size_t f = 0; f < rects.size(); ++f) {
        rects[f] = glm::ivec4(0, 0, sizes[f], sizes[f]);
      }
    }
    for (int f = 0; f < physics::kFaceCount; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      if (s.face_textures[fi] && s.face_texture_sizes[fi] == sizes[fi] && s.face_texture_format == color_format) {
        continue;
      }
      auto& t = s.face_textures[fi];
      t = gl::make_texture(gl);
      gl.BindTexture(GL_TEXTURE_2D, t.id());
      gl.TexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(color_format), sizes[fi], sizes[fi], 0, GL_RGBA,
                    settings.linear_float ? GL_HALF_FLOAT : GL_UNSIGNED_BYTE, nullptr);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      // Clamp: a face's edge texels must not blend with the opposite edge (seams).
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
      s.face_texture_sizes[fi] = sizes[fi];
    }
    s.face_texture_format = color_format;
    gl.BindTexture(GL_TEXTURE_2D, 0);
    if (auto st = gl::check_errors(gl, "face texture allocation"); !st) return st.error();

    // 1. Six normal renders, each copied into its face texture.
    SceneCamera cam;
    cam.projection = glm::perspective(glm::radians(90.0f), 1.0f, depth.x, depth.y);
    cam.eye = eye;
    for (int f = 0; f < physics::kFaceCount; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      const glm::ivec4 rect = rects[fi];
      if (rect.z <= 0 || rect.w <= 0) continue;  // no output pixel needs this face
      ++frame.faces_rendered;
      frame.texels_rendered += static_cast<long long>(rect.z) * rect.w;
      auto t0 = Clock::now();
      const int size = sizes[fi];
      if (direct) {
        gl.BindFramebuffer(GL_FRAMEBUFFER, s.direct_fbo.id());
        gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                                s.face_textures[fi].id(), 0);
        gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                   s.direct_depth.id());
        if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
          gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
          return make_error(ErrorCode::gl, "face texture framebuffer is incomplete");
        }
      } else {
        gl.BindFramebuffer(GL_FRAMEBUFFER, s.face_target.fbo.id());
      }
      gl.Viewport(0, 0, size, size);
      // glClear ignores the viewport: scissor it to the face's needed rectangle (gl-notes.md).
      gl.Enable(GL_SCISSOR_TEST);
      gl.Scissor(rect.x, rect.y, rect.z, rect.w);
      gl.ClearColor(sky.r, sky.g, sky.b, 1.0f);
      gl.ClearDepth(1.0);
      gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
      cam.view = to_mat4(physics::face_view_matrix(f, view.position));
      cam.scissor = rect;
      s.scene_pass.draw(gl, gpu, cam);
      gl.Disable(GL_SCISSOR_TEST);
      gl.Finish();
      frame.timings.faces_render += ms_since(t0);

      if (direct) continue;
      t0 = Clock::now();
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, s.face_target.fbo.id());
      gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
      gl.ActiveTexture(GL_TEXTURE0);
      gl.BindTexture(GL_TEXTURE_2D, s.face_textures[fi].id());
      gl.CopyTexSubImage2D(GL_TEXTURE_2D, 0, rect.x, rect.y, rect.x, rect.y, rect.z, rect.w);
      gl.Finish();
      frame.timings.faces_transfer += ms_since(t0);
    }
    if (direct) {
      gl.BindFramebuffer(GL_FRAMEBUFFER, s.direct_fbo.id());
      gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
      gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    }

    // 2. The sphere's texture coordinates, cached per velocity and tessellation.
    const auto t_sphere = Clock::now();
    // Uniform (the paper's) when a tessellation is given; adaptive per face otherwise, which
    // depends on the view too.
    const bool adaptive = settings.tessellation <= 0;
    const bool same_view = s.sphere_view.orientation == view.orientation &&
                           s.sphere_view.fov_y == view.fov_y && s.sphere_view.width == view.width &&
                           s.sphere_view.height == view.height;
    if (!s.sphere_valid || s.sphere_adaptive != adaptive || s.sphere.beta != view.velocity ||
        (adaptive ? !same_view : s.sphere.tessellation != settings.tessellation)) {
      if (adaptive) {
        s.sphere = physics::build_sphere_mesh(
            view.velocity, physics::plan_face_cells(view.velocity, pv, kTessellationTargetPx, 16,
                                                    kMaxAdaptiveCells));
      } else {
        s.sphere = physics::build_sphere_mesh(view.velocity, settings.tessellation);
      }
      s.sphere_valid = true;
      s.sphere_buffers_valid = false;
      s.sphere_adaptive = adaptive;
      s.sphere_view = view;
    }
    frame.tessellation = s.sphere.tessellation;

    // 3. Draw the textured sphere from its centre: OpenGL 1.1 calls only.
    gl.BindFramebuffer(GL_FRAMEBUFFER, s.output_target.fbo.id());
    gl.Viewport(0, 0, view.width, view.height);
    gl.Disable(GL_SCISSOR_TEST);
    gl.ClearColor(settings.uncovered_color.r, settings.uncovered_color.g,
                  settings.uncovered_color.b, settings.uncovered_color.a);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl.UseProgram(0);
    gl.BindVertexArray(0);
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    gl.Disable(GL_DEPTH_TEST);
    gl.Disable(GL_CULL_FACE);
    gl.Disable(GL_BLEND);
    gl.Disable(GL_LIGHTING);
    gl.MatrixMode(GL_PROJECTION);
    const glm::dmat4 proj = glm::perspective(view.fov_y, aspect, 0.05, 10.0);
    gl.LoadMatrixd(glm::value_ptr(proj));
    gl.MatrixMode(GL_MODELVIEW);
    const glm::dmat4 rot = glm::mat4_cast(glm::conjugate(view.orientation));
    gl.LoadMatrixd(glm::value_ptr(rot));
    gl.ActiveTexture(GL_TEXTURE0);
    gl.ClientActiveTexture(GL_TEXTURE0);
    gl.Enable(GL_TEXTURE_2D);
    gl.TexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
    gl.EnableClientState(GL_VERTEX_ARRAY);
    gl.EnableClientState(GL_TEXTURE_COORD_ARRAY);
    const bool buffers = settings.sphere_arrays == SphereArrays::buffers;
    const std::size_t position_bytes = s.sphere.positions.size() * sizeof(glm::vec3);
    if (buffers) {
      if (!s.sphere_buffers_valid) {
        // Uploaded once per sphere rebuild; the buffer objects themselves live as long as the
        // renderer.
        if (!s.sphere_vertices) s.sphere_vertices = gl::make_buffer(gl);
        if (!s.sphere_indices) s.sphere_indices = gl::make_buffer(gl);
        const std::size_t texcoord_bytes = s.sphere.texcoords.size() * sizeof(glm::vec2);
        gl.BindBuffer(GL_ARRAY_BUFFER, s.sphere_vertices.id());
        gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(position_bytes + texcoord_bytes),
                      nullptr, GL_STATIC_DRAW);
        gl.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(position_bytes),
                         s.sphere.positions.data());
        gl.BufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(position_bytes),
                         static_cast<GLsizeiptr>(texcoord_bytes), s.sphere.texcoords.data());
        gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, s.sphere_indices.id());
        gl.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                      static_cast<GLsizeiptr>(s.sphere.indices.size() * sizeof(std::uint32_t)),
                      s.sphere.indices.data(), GL_STATIC_DRAW);
        s.sphere_buffers_valid = true;
      }
      gl.BindBuffer(GL_ARRAY_BUFFER, s.sphere_vertices.id());
      gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, s.sphere_indices.id());
      gl.VertexPointer(3, GL_FLOAT, 0, buffer_offset(0));
      gl.TexCoordPointer(2, GL_FLOAT, 0, buffer_offset(position_bytes));
    } else {
      gl.VertexPointer(3, GL_FLOAT, 0, s.sphere.positions.data());
      gl.TexCoordPointer(2, GL_FLOAT, 0, s.sphere.texcoords.data());
    }
    for (int f = 0; f < physics::kFaceCount; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      if (rects[fi].z <= 0 || rects[fi].w <= 0) continue;  // a face no pixel sees
      const physics::IndexRange& r = s.sphere.faces[fi];
      gl.BindTexture(GL_TEXTURE_2D, s.face_textures[fi].id());
      if (buffers) {
        gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                        buffer_offset(r.first * sizeof(std::uint32_t)));
      } else {
        gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                        s.sphere.indices.data() + r.first);
      }
    }
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    gl.DisableClientState(GL_TEXTURE_COORD_ARRAY);
    gl.DisableClientState(GL_VERTEX_ARRAY);
    gl.Disable(GL_TEXTURE_2D);
    gl.BindTexture(GL_TEXTURE_2D, 0);
    gl.LoadIdentity();
    gl.MatrixMode(GL_PROJECTION);
    gl.LoadIdentity();
    gl.MatrixMode(GL_MODELVIEW);
    gl.Finish();
    frame.timings.sphere = ms_since(t_sphere);
  }

  // Read back, top row first.
  const auto t_read = Clock::now();
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, s.output_target.fbo.id());
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  const std::size_t w = static_cast<std::size_t>(view.width), h = static_cast<std::size_t>(view.height);
  if (settings.linear_float) {
    std::vector<float>& raw = s.rawf;
    raw.resize(w * h * 4);
    gl.ReadPixels(0, 0, view.width, view.height, GL_RGBA, GL_FLOAT, raw.data());
    frame.linear.width = view.width;
    frame.linear.height = view.height;
    frame.linear.channels = 4;
    frame.linear.pixels.resize(raw.size());
    for (std::size_t y = 0; y < h; ++y) {
      std::memcpy(frame.linear.pixels.data() + y * w * 4, raw.data() + (h - 1 - y) * w * 4,
                  w * 4 * sizeof(float));
    }
  } else {
    std::vector<std::uint8_t>& raw = s.raw8;
    raw.resize(w * h * 4);
    gl.ReadPixels(0, 0, view.width, view.height, GL_RGBA, GL_UNSIGNED_BYTE, raw.data());
    frame.srgb.width = view.width;
    frame.srgb.height = view.height;
    frame.srgb.channels = 4;
    frame.srgb.pixels.resize(raw.size());
    for (std::size_t y = 0; y < h; ++y) {
      std::memcpy(frame.srgb.pixels.data() + y * w * 4, raw.data() + (h - 1 - y) * w * 4, w * 4);
    }
  }
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  gl.Disable(GL_FRAMEBUFFER_SRGB);
  frame.timings.readback = ms_since(t_read);
  if (auto st = gl::check_errors(gl, "rendering the frame"); !st) return st.error();
  frame.timings.total = ms_since(t_start);
  return frame;
}

}  // namespace terrell::pipeline
