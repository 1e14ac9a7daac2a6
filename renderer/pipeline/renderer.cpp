// Terrell pipeline: the methods (see renderer.h).
#include "renderer/pipeline/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "renderer/physics/camera.h"
#include "renderer/physics/cube.h"
#include "renderer/physics/direction_cap.h"
#include "renderer/physics/doppler_color.h"
#include "renderer/physics/face_atlas.h"
#include "renderer/physics/relativity.h"
#include "renderer/pipeline/star_pass.h"
#include "renderer/scene/subdivide.h"

namespace terrell::pipeline {

Result<Method> parse_method(const std::string& name) {
  if (name == "sphere") return Method::sphere;
  if (name == "cubemap") return Method::cubemap;
  if (name == "exact") return Method::exact;
  if (name == "polygon") return Method::polygon;
  if (name == "plain") return Method::plain;
  return make_error(
      ErrorCode::invalid_argument,
      "method must be 'sphere', 'cubemap', 'exact', 'polygon' or 'plain' (got '" + name + "')",
      "render.method");
}

const char* to_string(Method method) {
  switch (method) {
    case Method::sphere: return "sphere";
    case Method::cubemap: return "cubemap";
    case Method::exact: return "exact";
    case Method::polygon: return "polygon";
    case Method::plain: break;
  }
  return "plain";
}

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// A colour + depth render target of one size and format; the colour is a texture (so later
// passes can sample it) unless `renderbuffer` (the paper's back buffer for the face copies).
struct Target {
  gl::Framebuffer fbo;
  gl::Texture color_texture;
  gl::Renderbuffer color, depth;
  int width = 0, height = 0;
  GLenum format = 0;
  bool renderbuffer = false;
};

GLenum pixel_type(GLenum format) {
  return format == GL_SRGB8_ALPHA8 ? GL_UNSIGNED_BYTE
         : format == GL_RGBA16F    ? GL_HALF_FLOAT
                                   : GL_FLOAT;
}

void allocate_texture(const gl::Api& gl, GLenum target, GLuint id, GLenum format, int width,
                      int height) {
  gl.BindTexture(target, id);
  if (target == GL_TEXTURE_CUBE_MAP) {
    for (int f = 0; f < physics::kFaceCount; ++f) {
      gl.TexImage2D(static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f), 0,
                    static_cast<GLint>(format), width, height, 0, GL_RGBA, pixel_type(format),
                    nullptr);
    }
  } else {
    gl.TexImage2D(target, 0, static_cast<GLint>(format), width, height, 0, GL_RGBA,
                  pixel_type(format), nullptr);
  }
  gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  // Clamp: a face's edge texels must not blend with the opposite edge (seams).
  gl.TexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  if (target == GL_TEXTURE_CUBE_MAP) gl.TexParameteri(target, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
  gl.BindTexture(target, 0);
}

Status make_target(const gl::Api& gl, Target& t, int width, int height, GLenum format,
                   bool renderbuffer = false) {
  if (t.fbo && t.width == width && t.height == height && t.format == format &&
      t.renderbuffer == renderbuffer) {
    return {};
  }
  t = Target{};
  t.fbo = gl::make_framebuffer(gl);
  t.depth = gl::make_renderbuffer(gl);
  gl.BindRenderbuffer(GL_RENDERBUFFER, t.depth.id());
  gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  gl.BindFramebuffer(GL_FRAMEBUFFER, t.fbo.id());
  if (renderbuffer) {
    t.color = gl::make_renderbuffer(gl);
    gl.BindRenderbuffer(GL_RENDERBUFFER, t.color.id());
    gl.RenderbufferStorage(GL_RENDERBUFFER, format, width, height);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t.color.id());
  } else {
    t.color_texture = gl::make_texture(gl);
    allocate_texture(gl, GL_TEXTURE_2D, t.color_texture.id(), format, width, height);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                            t.color_texture.id(), 0);
  }
  gl.BindRenderbuffer(GL_RENDERBUFFER, 0);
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
  t.renderbuffer = renderbuffer;
  return gl::check_errors(gl, "render target allocation");
}

glm::mat4 to_mat4(const glm::dmat4& m) { return glm::mat4(m); }

// Whether two views share everything the face plans depend on (not the position).
bool same_plan_view(const View& a, const View& b) {
  return a.orientation == b.orientation && a.velocity == b.velocity && a.fov_y == b.fov_y &&
         a.width == b.width && a.height == b.height && a.projection == b.projection;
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

// The camera-local -> world rotation of cube face f's 90-degree camera.
glm::dquat face_orientation(int f) {
  const physics::FaceBasis& b = physics::face_basis(f);
  return glm::normalize(glm::quat_cast(glm::dmat3(b.right, b.up, -b.forward)));
}

bool needs_rest_faces(Method m) {
  return m == Method::sphere || m == Method::cubemap || m == Method::exact;
}

// A perspective camera for drawing the observer's sky (the sphere, the polygon scene).
struct SkyCamera {
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};
  double fov_y = 1.5707963267948966;
  int width = 0, height = 0;
};

}  // namespace

struct Renderer::State {
  const gl::Api* gl = nullptr;
  int max_texture_size = 0;
  ScenePass scene_pass;
  DriverQuirks quirks;
  FenceBudget budget;  // this frame's: scene draws fence every quirks.fence_every_triangles
  SkyPass sky_pass;
  StarPass star_pass;
  AtlasLookupPass atlas_pass;  // holds the current atlas plan's tile table
  Target face_target;          // the back buffer the six faces are rendered into
  Target observed_target;      // the observer's picture before effects (or the final one)
  Target final_target;         // after the sky pass: effects, tone mapping, projections
  Target cube_face_target;     // panoramas: one observer-cube face at a time
  std::array<gl::Texture, physics::kFaceCount> face_textures;
  std::array<int, physics::kFaceCount> face_texture_sizes{};
  GLenum face_texture_format = 0;
  gl::Texture rest_cube;  // methods cubemap and exact: the six faces as one cube map
  int rest_cube_size = 0;
  GLenum rest_cube_format = 0;
  gl::Texture observer_cube;  // panoramas: the observer's sky as a cube map
  int observer_cube_size = 0;
  std::array<int, physics::kFaceCount> planned_sizes{};
  bool sizes_valid = false;
  View sizes_view;             // the view planned_sizes were planned for
  double sizes_quality = 0.0;  // and their texels per pixel
  std::array<physics::FaceFootprint, physics::kFaceCount> footprints{};
  bool footprints_valid = false;
  View footprints_view;
  // FaceTransfer::direct: a framebuffer the face textures are attached to, with a depth
  // buffer as large as the largest face.
  gl::Framebuffer direct_fbo;
  gl::Renderbuffer direct_depth;
  int direct_depth_size = 0;
  // Layout atlas: the plan (cached with the view), its texture and depth buffer (reallocated
  // only when the plan outgrows them, or is far smaller), and the sphere's triangles grouped
  // by tile for the tiles per face the sphere was grouped for.
  physics::FaceAtlas atlas;
  bool atlas_valid = false;
  View atlas_view;
  physics::FaceAtlasProbes atlas_probes;  // the plan's costly part, cached with the view alone
  bool atlas_probes_valid = false;
  View atlas_probes_view;
  physics::FaceAtlasOptions atlas_options;
  gl::Texture atlas_texture;
  int atlas_texture_w = 0, atlas_texture_h = 0;
  GLenum atlas_format = 0;
  gl::Renderbuffer atlas_depth;
  int atlas_depth_w = 0, atlas_depth_h = 0;
  std::array<std::vector<physics::IndexRange>, physics::kFaceCount> tile_ranges;
  std::array<int, physics::kFaceCount> grouped_tiles{};
  bool grouped_valid = false;
  // The sphere's vertices (positions, 2D texcoords, rest-frame directions) and indices.
  gl::Buffer sphere_vertices, sphere_indices;
  bool sphere_buffers_valid = false;
  std::vector<glm::vec3> sphere_rest;  // rest-frame direction per vertex (method cubemap)
  // Doppler colour table, cached per speed and illuminant.
  gl::Texture doppler_table;
  double table_speed = -1.0, table_illuminant = 0.0;
  physics::DopplerTable table;
  // Environment background, uploaded once per image.
  gl::Texture environment;
  std::shared_ptr<const image::ImageF> environment_source;
  // Method polygon with subdivision: the scene's meshes split, per (scene upload, levels).
  std::vector<GpuMesh> subdivided;
  std::uint64_t subdivided_scene = 0;
  int subdivided_levels = 0;
  // Read-back scratch, reused between frames.
  std::vector<std::uint8_t> raw8;
  std::vector<float> rawf;
  physics::SphereMesh sphere;
  bool sphere_valid = false;
  bool sphere_adaptive = false;
  View sphere_view;  // the view an adaptive sphere was planned for

  Status draw_background(const RenderSettings& settings, const SkyCamera& camera,
                         const glm::dvec3& beta, glm::vec4 clear);
  // Layout: cube (the rest cube map), atlas (the face atlas, one draw per tile) or faces (a
  // texture per face, skipping faces whose rect is empty).
  enum class SphereSource { faces, cube, atlas };
  void draw_sphere(const RenderSettings& settings, const SkyCamera& camera,
                   const std::array<glm::ivec4, physics::kFaceCount>& rects, SphereSource source);
  Status render_atlas(const GpuScene& gpu, const View& view, const RenderSettings& settings,
                      const physics::PerspectiveView& pv,
                      const std::optional<physics::DirectionCap>& scene_cap, int limit,
                      GLenum work_format, glm::vec2 depth, glm::vec4 clear, Frame* frame);
  Status prepare_doppler(const View& view, const RenderSettings& settings);
};

Renderer::Renderer() : s_(std::make_unique<State>()) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;

const physics::SphereMesh& Renderer::sphere() const { return s_->sphere; }
std::size_t Renderer::scene_programs() const { return s_->scene_pass.variant_count(); }
std::size_t Renderer::scene_programs_compiled() const { return s_->scene_pass.variants_compiled(); }
const DriverQuirks& Renderer::quirks() const { return s_->quirks; }
void Renderer::set_quirks(const DriverQuirks& quirks) { s_->quirks = quirks; }

Result<Renderer> Renderer::create(const context::Context& context) {
  Renderer r;
  r.s_->gl = &context.gl();
  r.s_->max_texture_size = context.info().max_texture_size;
  r.s_->quirks = quirks_for(context.info().renderer);
  auto pass = ScenePass::create(context.gl());
  if (!pass) return pass.error();
  r.s_->scene_pass = std::move(*pass);
  auto sky = SkyPass::create(context.gl());
  if (!sky) return sky.error();
  r.s_->sky_pass = std::move(*sky);
  auto stars = StarPass::create(context.gl());
  if (!stars) return stars.error();
  r.s_->star_pass = std::move(*stars);
  auto lookup = AtlasLookupPass::create(context.gl());
  if (!lookup) return lookup.error();
  r.s_->atlas_pass = std::move(*lookup);
  return r;
}

// Clears the bound framebuffer (within the scissor) to the background and draws what the
// background shows: an environment image or the star field, aberrated by `beta` (0 in the rest
// frame), for a perspective camera.
Status Renderer::State::draw_background(const RenderSettings& settings, const SkyCamera& camera,
                                        const glm::dvec3& beta, glm::vec4 clear) {
  const Background& bg = settings.background;
  gl->ClearColor(clear.r, clear.g, clear.b, clear.a);
  gl->ClearDepth(1.0);
  gl->Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  if (bg.kind == Background::Kind::environment && bg.environment) {
    if (environment_source != bg.environment) {
      const image::ImageF& img = *bg.environment;
      if (img.channels != 4) {
        return make_error(ErrorCode::invalid_argument, "environment image must be RGBA",
                          "scene.background");
      }
      environment = gl::make_texture(*gl);
      gl->BindTexture(GL_TEXTURE_2D, environment.id());
      gl->PixelStorei(GL_UNPACK_ALIGNMENT, 1);
      // Rows top to bottom in memory; GL's t = 0 is the first row: flip t in the shader's
      // latitude instead of the data (v = 0.5 + lat / pi puts +90 degrees at t = 1, the last
      // row), so upload bottom row first.
      std::vector<float> flipped(img.pixels.size());
      const std::size_t row = static_cast<std::size_t>(img.width) * 4;
      for (int y = 0; y < img.height; ++y) {
        std::memcpy(flipped.data() + static_cast<std::size_t>(y) * row,
                    img.pixels.data() + static_cast<std::size_t>(img.height - 1 - y) * row,
                    row * sizeof(float));
      }
      gl->TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA16F, img.width, img.height, 0, GL_RGBA, GL_FLOAT,
                     flipped.data());
      gl->GenerateMipmap(GL_TEXTURE_2D);
      gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
      gl->BindTexture(GL_TEXTURE_2D, 0);
      environment_source = bg.environment;
      if (auto st = gl::check_errors(*gl, "environment upload"); !st) return st;
    }
    SkyPassParams p;
    p.view.projection = physics::Projection::perspective;
    p.view.orientation = camera.orientation;
    p.view.fov_y = camera.fov_y;
    p.view.width = camera.width;
    p.view.height = camera.height;
    p.source = SkySource::equirect;
    p.texture = environment.id();
    p.lookup_beta = beta;
    sky_pass.draw(*gl, p);
  } else if (bg.kind == Background::Kind::stars) {
    star_pass.set_field(*gl, bg.star_count, bg.star_seed);
    StarPassParams p;
    const double aspect = static_cast<double>(camera.width) / camera.height;
    const glm::dmat4 proj = glm::perspective(camera.fov_y, aspect, 0.05, 10.0);
    p.view_proj = to_mat4(proj * glm::mat4_cast(glm::conjugate(camera.orientation)));
    const double t = std::tan(0.5 * camera.fov_y);
    p.tan_half = glm::vec2(static_cast<float>(t * aspect), static_cast<float>(t));
    p.viewport = glm::vec2(static_cast<float>(camera.width), static_cast<float>(camera.height));
    p.beta = glm::vec3(beta);
    p.brightness = bg.star_brightness;
    star_pass.draw(*gl, p);
  }
  return gl::check_errors(*gl, "background");
}

// Draws the aberrated sphere from its centre into the bound framebuffer with OpenGL 1.1-style
// calls: per face with its 2D texture (sphere), or at once with the rest cube map (cubemap).
void Renderer::State::draw_sphere(const RenderSettings& settings, const SkyCamera& camera,
                                  const std::array<glm::ivec4, physics::kFaceCount>& rects,
                                  SphereSource source) {
  const gl::Api& g = *gl;
  const bool cube = source == SphereSource::cube;
  g.UseProgram(0);
  g.BindVertexArray(0);
  g.BindBuffer(GL_ARRAY_BUFFER, 0);
  g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  g.Disable(GL_DEPTH_TEST);
  g.Disable(GL_CULL_FACE);
  g.Disable(GL_BLEND);
  g.Disable(GL_LIGHTING);
  g.MatrixMode(GL_PROJECTION);
  const double aspect = static_cast<double>(camera.width) / camera.height;
  const glm::dmat4 proj = glm::perspective(camera.fov_y, aspect, 0.05, 10.0);
  g.LoadMatrixd(glm::value_ptr(proj));
  g.MatrixMode(GL_MODELVIEW);
  const glm::dmat4 rot = glm::mat4_cast(glm::conjugate(camera.orientation));
  g.LoadMatrixd(glm::value_ptr(rot));
  g.ActiveTexture(GL_TEXTURE0);
  g.ClientActiveTexture(GL_TEXTURE0);
  const GLenum target = cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D;
  g.Enable(target);
  g.TexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
  g.EnableClientState(GL_VERTEX_ARRAY);
  g.EnableClientState(GL_TEXTURE_COORD_ARRAY);
  // Cube maps take the client-array path only through buffers (the rest directions live there).
  const bool buffers = cube || settings.sphere_arrays == SphereArrays::buffers;
  const std::size_t position_bytes = sphere.positions.size() * sizeof(glm::vec3);
  const std::size_t texcoord_bytes = sphere.texcoords.size() * sizeof(glm::vec2);
  if (buffers) {
    if (!sphere_buffers_valid) {
      // Uploaded once per sphere rebuild; the buffer objects live as long as the renderer.
      if (!sphere_vertices) sphere_vertices = gl::make_buffer(g);
      if (!sphere_indices) sphere_indices = gl::make_buffer(g);
      sphere_rest.resize(sphere.positions.size());
      for (std::size_t i = 0; i < sphere.positions.size(); ++i) {
        sphere_rest[i] =
            glm::vec3(physics::aberrate_to_rest(glm::dvec3(sphere.positions[i]), sphere.beta));
      }
      const std::size_t rest_bytes = sphere_rest.size() * sizeof(glm::vec3);
      g.BindBuffer(GL_ARRAY_BUFFER, sphere_vertices.id());
      g.BufferData(GL_ARRAY_BUFFER,
                   static_cast<GLsizeiptr>(position_bytes + texcoord_bytes + rest_bytes), nullptr,
                   GL_STATIC_DRAW);
      g.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(position_bytes),
                      sphere.positions.data());
      g.BufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(position_bytes),
                      static_cast<GLsizeiptr>(texcoord_bytes), sphere.texcoords.data());
      g.BufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(position_bytes + texcoord_bytes),
                      static_cast<GLsizeiptr>(rest_bytes), sphere_rest.data());
      g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, sphere_indices.id());
      g.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                   static_cast<GLsizeiptr>(sphere.indices.size() * sizeof(std::uint32_t)),
                   sphere.indices.data(), GL_STATIC_DRAW);
      sphere_buffers_valid = true;
    }
    g.BindBuffer(GL_ARRAY_BUFFER, sphere_vertices.id());
    g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, sphere_indices.id());
    g.VertexPointer(3, GL_FLOAT, 0, buffer_offset(0));
    if (cube) {
      g.TexCoordPointer(3, GL_FLOAT, 0, buffer_offset(position_bytes + texcoord_bytes));
    } else {
      g.TexCoordPointer(2, GL_FLOAT, 0, buffer_offset(position_bytes));
    }
  } else {
    g.VertexPointer(3, GL_FLOAT, 0, sphere.positions.data());
    g.TexCoordPointer(2, GL_FLOAT, 0, sphere.texcoords.data());
  }
  auto draw_range = [&](const physics::IndexRange& r) {
    if (r.count == 0) return;
    if (buffers) {
      g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                     buffer_offset(r.first * sizeof(std::uint32_t)));
    } else {
      g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                     sphere.indices.data() + r.first);
    }
  };
  if (cube) {
    g.BindTexture(GL_TEXTURE_CUBE_MAP, rest_cube.id());
    g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(sphere.indices.size()), GL_UNSIGNED_INT,
                   buffer_offset(0));
  } else if (source == SphereSource::atlas) {
    // One texture; each tile's triangles carry face coordinates, which the texture matrix
    // takes to the tile's place in the atlas (physics::atlas_uv_transform).
    g.BindTexture(GL_TEXTURE_2D, atlas_texture.id());
    g.MatrixMode(GL_TEXTURE);
    for (const physics::AtlasTile& t : atlas.tiles) {
      const glm::dvec4 a =
          physics::atlas_uv_transform(t, atlas.gutter, atlas_texture_w, atlas_texture_h);
      glm::dmat4 m(1.0);
      m[0][0] = a.x;
      m[3][0] = a.y;
      m[1][1] = a.z;
      m[3][1] = a.w;
      g.LoadMatrixd(glm::value_ptr(m));
      const auto& ranges = tile_ranges[static_cast<std::size_t>(t.face)];
      draw_range(ranges[static_cast<std::size_t>(t.j * t.tiles + t.i)]);
    }
    g.LoadIdentity();
    g.MatrixMode(GL_MODELVIEW);
  } else {
    for (int f = 0; f < physics::kFaceCount; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      if (rects[fi].z <= 0 || rects[fi].w <= 0) continue;  // a face no pixel sees
      g.BindTexture(GL_TEXTURE_2D, face_textures[fi].id());
      draw_range(sphere.faces[fi]);
    }
  }
  g.BindBuffer(GL_ARRAY_BUFFER, 0);
  g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  g.DisableClientState(GL_TEXTURE_COORD_ARRAY);
  g.DisableClientState(GL_VERTEX_ARRAY);
  g.Disable(target);
  g.BindTexture(target, 0);
  g.LoadIdentity();
  g.MatrixMode(GL_PROJECTION);
  g.LoadIdentity();
  g.MatrixMode(GL_MODELVIEW);
}

Status Renderer::State::prepare_doppler(const View& view, const RenderSettings& settings) {
  const double speed = glm::length(view.velocity);
  if (doppler_table && table_speed == speed && table_illuminant == settings.illuminant_k) {
    return {};
  }
  constexpr int kEntries = 256;
  const double g = physics::lorentz_gamma(speed);
  // D over the whole sky: from gamma (1 - beta) behind to gamma (1 + beta) ahead, widened a
  // little so the ends are inside the table.
  const double d_min = std::min(0.9, g * (1.0 - speed) * 0.99);
  const double d_max = std::max(1.1, g * (1.0 + speed) * 1.01);
  table = physics::make_doppler_table(physics::DopplerColorModel(settings.illuminant_k), d_min,
                                      d_max, kEntries);
  std::vector<glm::vec3> texels(static_cast<std::size_t>(kEntries) * 3);
  for (int i = 0; i < kEntries; ++i) {
    for (int k = 0; k < 3; ++k) {
      texels[static_cast<std::size_t>(k * kEntries + i)] =
          table.matrices[static_cast<std::size_t>(i)][k];
    }
  }
  if (!doppler_table) doppler_table = gl::make_texture(*gl);
  gl->BindTexture(GL_TEXTURE_2D, doppler_table.id());
  gl->PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl->TexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, kEntries, 3, 0, GL_RGB, GL_FLOAT, texels.data());
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  gl->BindTexture(GL_TEXTURE_2D, 0);
  table_speed = speed;
  table_illuminant = settings.illuminant_k;
  return gl::check_errors(*gl, "Doppler table upload");
}

// Layout atlas: plans the tiles for this view (cached; with the scene's cap of rest directions
// when given, dropping the tiles no pixel sees the scene through), renders each seen tile of each
// face into its place in the atlas texture (directly, or through the back buffer and one copy),
// and fills the frame's face statistics.
Status Renderer::State::render_atlas(const GpuScene& gpu, const View& view,
                                     const RenderSettings& settings,
                                     const physics::PerspectiveView& pv,
                                     const std::optional<physics::DirectionCap>& scene_cap,
                                     int limit, GLenum work_format, glm::vec2 depth,
                                     glm::vec4 clear, Frame* frame) {
  const gl::Api& g = *gl;
  physics::FaceAtlasOptions o;
  o.texels_per_pixel = settings.face_texels_per_pixel;
  o.max_size = limit;
  o.tile_cost_texels = kAtlasTileCostTexels +
                       kAtlasTileCostPerTriangle * static_cast<double>(gpu.scene->stats.triangles);
  // Tiles must not split a sphere cell: at most the largest power of two dividing the cells.
  o.max_tiles = settings.tessellation > 0 ? std::min(physics::kMaxAtlasTiles,
                                                     settings.tessellation & -settings.tessellation)
                                          : physics::kMaxAtlasTiles;
  o.scene_cap = scene_cap;  // widened by FaceAtlasOptions::scene_margin_texels
  const bool same = atlas_valid && same_plan_view(atlas_view, view) &&
                    atlas_options.scene_cap == o.scene_cap &&
                    atlas_options.texels_per_pixel == o.texels_per_pixel &&
                    atlas_options.max_size == o.max_size &&
                    atlas_options.tile_cost_texels == o.tile_cost_texels &&
                    atlas_options.max_tiles == o.max_tiles;
  if (!same) {
    if (!atlas_probes_valid || !same_plan_view(atlas_probes_view, view)) {
      atlas_probes = physics::probe_face_atlas(view.velocity, pv, o.margin_px);
      atlas_probes_view = view;
      atlas_probes_valid = true;
    }
    atlas = physics::plan_face_atlas(atlas_probes, o);
    atlas_options = o;
    atlas_view = view;
    atlas_valid = true;
  }
  const int w = std::max(1, atlas.width), h = std::max(1, atlas.height);
  // Capacity in steps of 256 texels (clamped to the limit), so that a moving view does not
  // reallocate every frame.
  auto capacity = [limit](int n) { return std::min(limit, (n + 255) / 256 * 256); };
  const bool outgrown =
      !atlas_texture || atlas_texture_w < w || atlas_texture_h < h || atlas_format != work_format;
  const bool oversized =
      static_cast<long long>(atlas_texture_w) * atlas_texture_h > 4LL * capacity(w) * capacity(h);
  if (outgrown || oversized) {
    atlas_texture = gl::make_texture(g);
    atlas_texture_w = capacity(w);
    atlas_texture_h = capacity(h);
    allocate_texture(g, GL_TEXTURE_2D, atlas_texture.id(), work_format, atlas_texture_w,
                     atlas_texture_h);
    atlas_format = work_format;
  }
  // The per-pixel lookup's table follows the plan and the texture's size.
  if (!same || outgrown || oversized)
    atlas_pass.set_tiles(g, atlas, atlas_texture_w, atlas_texture_h);
  const bool direct = settings.transfer == FaceTransfer::direct;
  if (direct) {
    if (!direct_fbo) direct_fbo = gl::make_framebuffer(g);
    if (!atlas_depth || atlas_depth_w != atlas_texture_w || atlas_depth_h != atlas_texture_h) {
      atlas_depth = gl::make_renderbuffer(g);
      g.BindRenderbuffer(GL_RENDERBUFFER, atlas_depth.id());
      g.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, atlas_texture_w,
                            atlas_texture_h);
      g.BindRenderbuffer(GL_RENDERBUFFER, 0);
      atlas_depth_w = atlas_texture_w;
      atlas_depth_h = atlas_texture_h;
    }
    g.BindFramebuffer(GL_FRAMEBUFFER, direct_fbo.id());
    g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, atlas_texture.id(),
                           0);
    g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                              atlas_depth.id());
    if (g.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      g.BindFramebuffer(GL_FRAMEBUFFER, 0);
      return make_error(ErrorCode::gl, "face atlas framebuffer is incomplete");
    }
  } else {
    if (auto st = make_target(g, face_target, atlas_texture_w, atlas_texture_h, work_format, true);
        !st) {
      return st;
    }
    g.BindFramebuffer(GL_FRAMEBUFFER, face_target.fbo.id());
  }
  if (auto st = gl::check_errors(g, "face atlas allocation"); !st) return st;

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
  cam.eye = glm::vec3(view.position);
  const double near = static_cast<double>(depth.x), far = static_cast<double>(depth.y);
  const int gut = atlas.gutter;
  std::array<bool, physics::kFaceCount> seen{};
  for (const physics::AtlasTile& t : atlas.tiles) {
    const double gs = gut * (t.s1 - t.s0) / t.width, gt = gut * (t.t1 - t.t0) / t.height;
    cam.projection = to_mat4(glm::frustum((t.s0 - gs) * near, (t.s1 + gs) * near,
                                          (t.t0 - gt) * near, (t.t1 + gt) * near, near, far));
    cam.view = to_mat4(physics::face_view_matrix(t.face, view.position));
    const glm::ivec4 rect(t.x, t.y, t.width + 2 * gut, t.height + 2 * gut);
    cam.scissor = rect;
    g.Viewport(rect.x, rect.y, rect.z, rect.w);
    if (auto st = scene_pass.draw(g, gpu, cam, nullptr, &budget); !st) {
      g.Disable(GL_SCISSOR_TEST);
      return st;
    }
    seen[static_cast<std::size_t>(t.face)] = true;
  }
  g.Disable(GL_SCISSOR_TEST);
  g.Finish();
  frame->timings.faces_render += ms_since(t0);
  if (!direct) {
    t0 = Clock::now();
    g.BindFramebuffer(GL_READ_FRAMEBUFFER, face_target.fbo.id());
    g.ReadBuffer(GL_COLOR_ATTACHMENT0);
    g.ActiveTexture(GL_TEXTURE0);
    g.BindTexture(GL_TEXTURE_2D, atlas_texture.id());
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

Result<Frame> Renderer::render(const GpuScene& gpu, const View& view,
                               const RenderSettings& settings, const StopToken& stop) {
  const gl::Api& gl = *s_->gl;
  State& s = *s_;
  const auto t_start = Clock::now();
  Frame frame;
  frame.width = view.width;
  frame.height = view.height;
  frame.is_float = settings.linear_float;
  s.budget.begin(gl, s.quirks.fence_every_triangles, &stop);
  // Whichever way the frame ends, its last fence goes with it.
  struct BudgetEnd {
    State& s;
    ~BudgetEnd() { s.budget.end(*s.gl); }
  } budget_end{s};
  if (!std::isfinite(settings.exposure_ev) || std::abs(settings.exposure_ev) > 64.0) {
    return make_error(ErrorCode::invalid_argument, "exposure must be a finite EV in [-64, 64]",
                      "image.exposure");
  }
  if (!(settings.illuminant_k >= 1000.0 && settings.illuminant_k <= 40000.0)) {
    return make_error(ErrorCode::invalid_argument, "illuminant_k must be in [1000, 40000] K",
                      "render.illuminant_k");
  }
  const Method method = settings.method;
  if (settings.polygon_subdivision < 0 || settings.polygon_subdivision > 4) {
    return make_error(ErrorCode::invalid_argument, "polygon_subdivision must be in [0, 4]",
                      "render.polygon_subdivision");
  }
  const std::vector<GpuMesh>* polygon_meshes = nullptr;
  if (method == Method::polygon && settings.polygon_subdivision > 0) {
    if (s.subdivided_scene != gpu.id || s.subdivided_levels != settings.polygon_subdivision) {
      s.subdivided.clear();
      s.subdivided_scene = 0;
      auto split = scene::subdivide_meshes(gpu.scene->meshes, settings.polygon_subdivision);
      if (!split) return split.error();
      std::size_t bytes = 0;
      auto uploaded = upload_meshes(gl, *split, &bytes);
      if (!uploaded) return uploaded.error();
      s.subdivided = std::move(*uploaded);
      s.subdivided_scene = gpu.id;
      s.subdivided_levels = settings.polygon_subdivision;
    }
    polygon_meshes = &s.subdivided;
  }
  const bool float_out = settings.linear_float;
  const bool panorama = view.projection != physics::Projection::perspective;
  const bool effects = settings.effects.doppler || settings.effects.searchlight;
  const bool tone =
      !float_out && (settings.tonemap != Tonemap::clamp || settings.exposure_ev != 0.0);
  // The sky pass runs for effects, tone mapping, panoramas and method exact; everything before
  // it is then linear half float.
  const bool post = effects || tone || panorama || method == Method::exact;
  const GLenum work_format = (post || float_out) ? GL_RGBA16F : GL_SRGB8_ALPHA8;
  const GLenum final_format = float_out ? GL_RGBA32F : GL_SRGB8_ALPHA8;
  const glm::vec3 eye(view.position);
  const glm::vec2 depth = depth_range_for(gpu.scene->bounds, eye);
  // The clear colour: the background colour, else the scene's own.
  const glm::vec4 sky4(settings.background.kind == Background::Kind::color
                           ? settings.background.color
                           : gpu.scene->background,
                       1.0f);
  physics::SkyView sky_view;
  sky_view.projection = view.projection;
  sky_view.orientation = view.orientation;
  sky_view.fov_y = view.fov_y;
  sky_view.width = view.width;
  sky_view.height = view.height;
  const physics::PerspectiveView pv = physics::as_perspective(sky_view);
  const int limit =
      std::min(kMaxFaceSize, s.max_texture_size > 0 ? s.max_texture_size : kMaxFaceSize);

  // Linear shading results are stored sRGB-encoded in 8-bit targets (or as half floats).
  gl.Enable(GL_FRAMEBUFFER_SRGB);

  // 1. The rest-frame faces: six normal renders, each copied into its face texture (sphere) or
  //    cube-map face (cubemap, exact).
  std::array<glm::ivec4, physics::kFaceCount> rects{};
  const bool cube = method == Method::cubemap || method == Method::exact;
  const Background::Kind bg_kind = settings.background.kind;
  const bool use_atlas = method == Method::sphere && !panorama && settings.face_size == 0 &&
                         settings.footprint && settings.layout == FaceLayout::atlas &&
                         (bg_kind == Background::Kind::scene || bg_kind == Background::Kind::color);
  if (needs_rest_faces(method) && settings.face_size == 0 &&
      !(settings.face_texels_per_pixel > 0.0 && settings.face_texels_per_pixel <= 16.0)) {
    return make_error(ErrorCode::invalid_argument, "face_texels_per_pixel must be in (0, 16]",
                      "render.face_texels_per_pixel");
  }
  // The atlas looked up per pixel (else the sphere's triangles sample it).
  const bool per_pixel =
      use_atlas && settings.atlas_lookup == AtlasLookup::per_pixel && settings.tessellation == 0;
  // RenderSettings::scene_footprint: the rest directions the scene's box lies in, from outside
  // it (none from inside: it is seen all around). The plan drops the tiles outside them and
  // the lookup shades only their pixels.
  std::optional<physics::DirectionCap> scene_cap;
  const scene::Bounds& bounds = gpu.scene->bounds;
  if (per_pixel && settings.scene_footprint && !bounds.empty) {
    scene_cap =
        physics::box_direction_cap(view.position, glm::dvec3(bounds.min), glm::dvec3(bounds.max));
  }
  if (use_atlas) {
    if (auto st = s.render_atlas(gpu, view, settings, pv, scene_cap, limit, work_format, depth,
                                 sky4, &frame);
        !st) {
      return st.error();
    }
  } else if (needs_rest_faces(method)) {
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
        s.planned_sizes = panorama
                              ? physics::plan_sky_face_sizes(
                                    view.velocity, physics::sky_pixels_per_radian(sky_view),
                                    settings.face_texels_per_pixel, 32, std::min(limit, 2048))
                              : physics::plan_face_sizes(view.velocity, pv,
                                                         settings.face_texels_per_pixel, 32, limit);
        s.sizes_view = view;
        s.sizes_quality = settings.face_texels_per_pixel;
        s.sizes_valid = true;
      }
      sizes = s.planned_sizes;
    }
    const int face = *std::max_element(sizes.begin(), sizes.end());
    // A cube map's faces are all one size, the largest face's, which at high speed is several
    // times the others (the magnified rear of the sky at the image's edges). Each face is still
    // rendered at its own 1/D size and magnified into the cube face by a linear blit (no
    // texel the rule does not ask for is shaded); `render_sizes` are the sizes rendered.
    const std::array<int, physics::kFaceCount> render_sizes = sizes;
    if (cube) sizes.fill(face);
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
    }
    // The back buffer: for the copy path, and for cube faces rendered below the cube's size
    // (magnified by a blit even when rendering directly).
    if (!direct || cube) {
      if (auto st = make_target(gl, s.face_target, face, face, work_format, true); !st) {
        return st.error();
      }
    }
    // Which texels of each face some output pixel samples (cached with the view). Panoramas
    // see every face whole; the exact method's mipmaps average whole faces, so it renders
    // whole faces too (a stale texel would leak into the coarse levels).
    if (settings.footprint && !panorama && method != Method::exact) {
      if (!s.footprints_valid || !same_plan_view(s.footprints_view, view)) {
        s.footprints = physics::plan_face_footprints(view.velocity, pv);
        s.footprints_view = view;
        s.footprints_valid = true;
      }
      for (std::size_t f = 0; f < rects.size(); ++f) {
        rects[f] =
            s.footprints[f].seen ? footprint_rect(s.footprints[f], render_sizes[f]) : glm::ivec4(0);
      }
    } else {
      for (std::size_t f = 0; f < rects.size(); ++f) {
        rects[f] = glm::ivec4(0, 0, render_sizes[f], render_sizes[f]);
      }
    }
    if (cube) {
      if (!s.rest_cube || s.rest_cube_size != face || s.rest_cube_format != work_format) {
        s.rest_cube = gl::make_texture(gl);
        allocate_texture(gl, GL_TEXTURE_CUBE_MAP, s.rest_cube.id(), work_format, face, face);
        s.rest_cube_size = face;
        s.rest_cube_format = work_format;
      }
    } else {
      for (int f = 0; f < physics::kFaceCount; ++f) {
        const auto fi = static_cast<std::size_t>(f);
        if (s.face_textures[fi] && s.face_texture_sizes[fi] == sizes[fi] &&
            s.face_texture_format == work_format) {
          continue;
        }
        s.face_textures[fi] = gl::make_texture(gl);
        allocate_texture(gl, GL_TEXTURE_2D, s.face_textures[fi].id(), work_format, sizes[fi],
                         sizes[fi]);
        s.face_texture_sizes[fi] = sizes[fi];
      }
      s.face_texture_format = work_format;
    }
    if (auto st = gl::check_errors(gl, "face texture allocation"); !st) return st.error();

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
      // Direct rendering draws into the face texture itself; a cube face rendered below the
      // cube's size goes through the back buffer and a magnifying blit instead.
      const int scale = sizes[fi] / render_sizes[fi];
      const bool direct_face = direct && scale == 1;
      const int size = render_sizes[fi];
      const GLenum face_target =
          cube ? static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f) : GL_TEXTURE_2D;
      const GLuint face_texture = cube ? s.rest_cube.id() : s.face_textures[fi].id();
      if (direct_face) {
        gl.BindFramebuffer(GL_FRAMEBUFFER, s.direct_fbo.id());
        gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, face_target, face_texture, 0);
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
      SkyCamera face_cam{face_orientation(f), 1.5707963267948966, size, size};
      if (auto st = s.draw_background(settings, face_cam, glm::dvec3(0.0), sky4); !st) {
        gl.Disable(GL_SCISSOR_TEST);
        return st.error();
      }
      cam.view = to_mat4(physics::face_view_matrix(f, view.position));
      cam.scissor = rect;
      const Status drawn = s.scene_pass.draw(gl, gpu, cam, nullptr, &s.budget);
      gl.Disable(GL_SCISSOR_TEST);
      if (!drawn) return drawn.error();
      gl.Finish();
      frame.timings.faces_render += ms_since(t0);

      if (direct_face) continue;
      t0 = Clock::now();
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, s.face_target.fbo.id());
      gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
      if (scale == 1) {
        gl.ActiveTexture(GL_TEXTURE0);
        gl.BindTexture(cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D, face_texture);
        gl.CopyTexSubImage2D(face_target, 0, rect.x, rect.y, rect.x, rect.y, rect.z, rect.w);
        gl.BindTexture(cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D, 0);
      } else {
        // A face rendered below the cube's size: magnified into it (bilinear).
        if (!s.direct_fbo) s.direct_fbo = gl::make_framebuffer(gl);
        gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, s.direct_fbo.id());
        gl.FramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, face_target,
                                face_texture, 0);
        gl.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, 0);
        const glm::ivec4 d = rect * scale;
        gl.BlitFramebuffer(rect.x, rect.y, rect.x + rect.z, rect.y + rect.w, d.x, d.y, d.x + d.z,
                           d.y + d.w, GL_COLOR_BUFFER_BIT, GL_LINEAR);
        gl.FramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
        gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
      }
      gl.Finish();
      frame.timings.faces_transfer += ms_since(t0);
    }
    if (direct) {
      gl.BindFramebuffer(GL_FRAMEBUFFER, s.direct_fbo.id());
      gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
      gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    }
    if (cube) {
      // Method exact minifies the faces ahead (solid angle shrinks by D^2): trilinear mipmaps.
      // Method cubemap samples like sphere: bilinear, no mipmaps.
      const auto t0 = Clock::now();
      gl.BindTexture(GL_TEXTURE_CUBE_MAP, s.rest_cube.id());
      if (method == Method::exact) {
        gl.GenerateMipmap(GL_TEXTURE_CUBE_MAP);
        gl.TexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      } else {
        gl.TexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      }
      gl.BindTexture(GL_TEXTURE_CUBE_MAP, 0);
      gl.Enable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
      gl.Finish();
      frame.timings.faces_transfer += ms_since(t0);
    }
  }

  // 2. The sphere's texture coordinates (sphere, cubemap), cached per velocity and
  //    tessellation: uniform (the paper's) when a tessellation is given, adaptive per face
  //    otherwise, which depends on the view too (panoramas: the six observer-cube views).
  const auto t_sphere = Clock::now();
  if ((method == Method::sphere || method == Method::cubemap) && !per_pixel) {
    const bool adaptive = settings.tessellation <= 0;
    const bool same_view = same_plan_view(s.sphere_view, view);
    if (!s.sphere_valid || s.sphere_adaptive != adaptive || s.sphere.beta != view.velocity ||
        (adaptive ? !same_view : s.sphere.tessellation != settings.tessellation)) {
      if (adaptive) {
        std::array<int, physics::kFaceCount> cells{};
        if (panorama) {
          const int n = std::clamp(static_cast<int>(2.0 * physics::sky_pixels_per_radian(sky_view)),
                                   64, 2048);
          for (int f = 0; f < physics::kFaceCount; ++f) {
            physics::PerspectiveView fv;
            fv.orientation = face_orientation(f);
            fv.width = fv.height = n;
            const auto c = physics::plan_face_cells(view.velocity, fv, kTessellationTargetPx, 16,
                                                    kMaxAdaptiveCells);
            for (std::size_t k = 0; k < cells.size(); ++k) cells[k] = std::max(cells[k], c[k]);
          }
        } else {
          cells = physics::plan_face_cells(view.velocity, pv, kTessellationTargetPx, 16,
                                           kMaxAdaptiveCells);
        }
        s.sphere = physics::build_sphere_mesh(view.velocity, cells);
      } else {
        s.sphere = physics::build_sphere_mesh(view.velocity, settings.tessellation);
      }
      s.sphere_valid = true;
      s.sphere_buffers_valid = false;
      s.grouped_valid = false;
      s.sphere_adaptive = adaptive;
      s.sphere_view = view;
    }
    frame.tessellation = s.sphere.tessellation;
    if (use_atlas) {
      std::array<int, physics::kFaceCount> tiles{};
      for (std::size_t f = 0; f < tiles.size(); ++f)
        tiles[f] = std::max(1, s.atlas.tiles_per_face[f]);
      if (!s.grouped_valid || s.grouped_tiles != tiles) {
        s.tile_ranges = physics::group_by_tiles(s.sphere, tiles);
        s.grouped_tiles = tiles;
        s.grouped_valid = true;
        s.sphere_buffers_valid = false;  // the index order changed
      }
    }
  }

  // Where the per-pixel lookup can see the scene (RenderSettings::scene_footprint): nullopt,
  // everywhere; else the pixels of the plan's lookup cap, aberrated (none for an empty scene).
  std::optional<physics::PixelRect> scene_rect;
  if (per_pixel && settings.scene_footprint) {
    if (bounds.empty) {
      scene_rect = physics::PixelRect{};
    } else if (s.atlas.scene_cap) {
      scene_rect = physics::cap_pixel_rect(
          pv, physics::aberrate_cap_to_observer(*s.atlas.scene_cap, view.velocity));
    }
  }

  // 3. The observer's picture for a perspective camera into the bound framebuffer.
  auto draw_observed = [&](const SkyCamera& c) -> Status {
    if (per_pixel) {
      gl.Disable(GL_SCISSOR_TEST);
      if (scene_rect) {
        // The background outside the scene's rectangle: the colour the atlas was cleared to.
        gl.ClearColor(sky4.r, sky4.g, sky4.b, sky4.a);
        gl.Clear(GL_COLOR_BUFFER_BIT);
        frame.lookup_pixels = scene_rect->area();
        if (scene_rect->empty()) return {};
        gl.Enable(GL_SCISSOR_TEST);
        gl.Scissor(scene_rect->x0, c.height - scene_rect->y1, scene_rect->x1 - scene_rect->x0,
                   scene_rect->y1 - scene_rect->y0);
      } else {
        frame.lookup_pixels = static_cast<long long>(c.width) * c.height;
      }
      s.atlas_pass.draw(gl, {.orientation = c.orientation,
                             .fov_y = c.fov_y,
                             .width = c.width,
                             .height = c.height,
                             .beta = view.velocity,
                             .atlas = s.atlas_texture.id(),
                             .uncovered = settings.uncovered_color,
                             .scene_cap = s.atlas.scene_cap,
                             .background = sky4});
      gl.Disable(GL_SCISSOR_TEST);
      return {};
    }
    if (method == Method::sphere || method == Method::cubemap) {
      gl.Disable(GL_SCISSOR_TEST);
      gl.ClearColor(settings.uncovered_color.r, settings.uncovered_color.g,
                    settings.uncovered_color.b, settings.uncovered_color.a);
      gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
      s.draw_sphere(settings, c, rects,
                    method == Method::cubemap ? State::SphereSource::cube
                    : use_atlas               ? State::SphereSource::atlas
                                              : State::SphereSource::faces);
      return {};
    }
    // plain and polygon: the scene itself, with each vertex aberrated for polygon.
    const auto t0 = Clock::now();
    gl.Disable(GL_SCISSOR_TEST);
    const glm::dvec3 beta = method == Method::polygon ? view.velocity : glm::dvec3(0.0);
    if (auto st = s.draw_background(settings, c, beta, sky4); !st) return st;
    SceneCamera cam;
    const glm::dmat4 world_from_camera =
        glm::translate(glm::dmat4(1.0), view.position) * glm::mat4_cast(c.orientation);
    cam.view = to_mat4(glm::inverse(world_from_camera));
    cam.projection = glm::perspective(static_cast<float>(c.fov_y),
                                      static_cast<float>(c.width) / static_cast<float>(c.height),
                                      depth.x, depth.y);
    cam.eye = eye;
    cam.aberration_beta = glm::vec3(beta);
    if (auto st = s.scene_pass.draw(gl, gpu, cam, polygon_meshes, &s.budget); !st) return st;
    gl.Finish();
    frame.timings.faces_render += ms_since(t0);
    return {};
  };
  SkyPassParams sky_params;
  sky_params.view = sky_view;
  sky_params.effect_beta = view.velocity;
  sky_params.doppler = settings.effects.doppler;
  sky_params.searchlight = settings.effects.searchlight;
  sky_params.exposure_scale = float_out ? 1.0 : std::exp2(settings.exposure_ev);
  sky_params.tonemap = float_out ? Tonemap::none : settings.tonemap;
  if (settings.effects.doppler) {
    if (auto st = s.prepare_doppler(view, settings); !st) return st.error();
    sky_params.doppler_table = s.doppler_table.id();
    sky_params.log_d_min = s.table.log_d_min;
    sky_params.log_d_max = s.table.log_d_max;
    sky_params.doppler_table_size = static_cast<int>(s.table.matrices.size());
  }
  const Target* result = nullptr;
  const SkyCamera out_cam{view.orientation, view.fov_y, view.width, view.height};
  if (method == Method::exact || panorama) {
    if (method == Method::exact) {
      sky_params.source = SkySource::cube;
      sky_params.texture = s.rest_cube.id();
      sky_params.lookup_beta = view.velocity;
    } else {
      // The observer's sky into a cube map (each face a 90-degree perspective view drawn by
      // the method), then resampled into the projection with no aberration left to apply.
      const int n =
          std::clamp(static_cast<int>(std::ceil(2.0 * physics::sky_pixels_per_radian(sky_view))),
                     64, std::min(limit, 2048));
      if (!s.observer_cube || s.observer_cube_size != n) {
        s.observer_cube = gl::make_texture(gl);
        allocate_texture(gl, GL_TEXTURE_CUBE_MAP, s.observer_cube.id(), GL_RGBA16F, n, n);
        s.observer_cube_size = n;
      }
      if (auto st = make_target(gl, s.cube_face_target, n, n, GL_RGBA16F); !st) return st.error();
      for (int f = 0; f < physics::kFaceCount; ++f) {
        gl.BindFramebuffer(GL_FRAMEBUFFER, s.cube_face_target.fbo.id());
        gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0,
                                static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f),
                                s.observer_cube.id(), 0);
        gl.Viewport(0, 0, n, n);
        if (auto st = draw_observed(SkyCamera{face_orientation(f), 1.5707963267948966, n, n});
            !st) {
          return st.error();
        }
      }
      gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                              s.cube_face_target.color_texture.id(), 0);
      gl.Enable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
      sky_params.source = SkySource::cube;
      sky_params.texture = s.observer_cube.id();
      sky_params.lookup_beta = glm::dvec3(0.0);
    }
    if (auto st = make_target(gl, s.final_target, view.width, view.height, final_format); !st) {
      return st.error();
    }
    gl.BindFramebuffer(GL_FRAMEBUFFER, s.final_target.fbo.id());
    gl.Viewport(0, 0, view.width, view.height);
    gl.Disable(GL_SCISSOR_TEST);
    s.sky_pass.draw(gl, sky_params);
    result = &s.final_target;
  } else {
    if (auto st = make_target(gl, s.observed_target, view.width, view.height, work_format); !st) {
      return st.error();
    }
    gl.BindFramebuffer(GL_FRAMEBUFFER, s.observed_target.fbo.id());
    gl.Viewport(0, 0, view.width, view.height);
    if (auto st = draw_observed(out_cam); !st) return st.error();
    result = &s.observed_target;
    if (post) {
      if (auto st = make_target(gl, s.final_target, view.width, view.height, final_format); !st) {
        return st.error();
      }
      gl.BindFramebuffer(GL_FRAMEBUFFER, s.final_target.fbo.id());
      gl.Viewport(0, 0, view.width, view.height);
      sky_params.source = SkySource::image;
      sky_params.texture = s.observed_target.color_texture.id();
      s.sky_pass.draw(gl, sky_params);
      result = &s.final_target;
    }
  }
  gl.Finish();
  if (method != Method::plain && method != Method::polygon) {
    frame.timings.sphere = ms_since(t_sphere);
  } else {
    frame.timings.sphere = std::max(0.0, ms_since(t_sphere) - frame.timings.faces_render);
  }

  // Read back, top row first (not for a frame that was stopped meanwhile).
  if (s.budget.check_stop()) {
    return make_error(ErrorCode::deadline_exceeded,
                      "the render was stopped (its deadline passed or it was cancelled)");
  }
  const auto t_read = Clock::now();
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, result->fbo.id());
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  const std::size_t w = static_cast<std::size_t>(view.width),
                    h = static_cast<std::size_t>(view.height);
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
  if (settings.doppler_channel) {
    frame.doppler.assign(w * h, 0.0f);
    for (std::size_t y = 0; y < h; ++y) {
      for (std::size_t x = 0; x < w; ++x) {
        const auto dir = physics::sky_pixel_to_direction(
            sky_view, glm::dvec2(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5));
        if (dir) {
          frame.doppler[y * w + x] =
              static_cast<float>(physics::doppler_from_seen(*dir, view.velocity));
        }
      }
    }
  }
  frame.timings.total = ms_since(t_start);
  frame.quirk_fences = s.budget.fences();
  return frame;
}

}  // namespace terrell::pipeline
