// Terrell pipeline: the methods (see renderer.h). A frame is planned (frame_plan.h: GL-free),
// then executed pass by pass: the rest-frame faces (face_pass.h), the observer's picture (the
// sphere, the per-pixel atlas lookup, or the scene drawn directly), the sky pass (effects, tone
// mapping, projections) and the read-back.
#include "renderer/pipeline/renderer.h"
#include "renderer/core/clock.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "renderer/physics/doppler_color.h"
#include "renderer/physics/relativity.h"
#include "renderer/pipeline/atlas_pass.h"
#include "renderer/pipeline/background_pass.h"
#include "renderer/pipeline/face_pass.h"
#include "renderer/pipeline/fence_budget.h"
#include "renderer/pipeline/frame_plan.h"
#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/memo.h"
#include "renderer/pipeline/render_target.h"
#include "renderer/pipeline/scene_pass.h"
#include "renderer/pipeline/sky_cache.h"
#include "renderer/pipeline/sky_pass.h"
#include "renderer/pipeline/sphere_pass.h"
#include "renderer/scene/subdivide.h"

namespace terrell::pipeline {

namespace {

constexpr double kFaceFov = 1.5707963267948966;  // 90 degrees: a cube face's camera

// What one frame draws with, once planned.
struct FrameInputs {
  const GpuScene& gpu;
  const View& view;
  const RenderSettings& settings;
  const FramePlan& plan;
  glm::vec2 depth;                             // near, far
  const std::vector<GpuMesh>* polygon_meshes;  // method polygon, subdivided; else null
  // Other methods with moving bodies and polygon_subdivision: their meshes subdivided (the
  // others empty), else null.
  const std::vector<GpuMesh>* moving_meshes;
};

// Reads the bound read framebuffer's RGBA pixels of `type` into `image`, top row first (GL's
// rows run bottom to top), through `scratch`.
template <class Pixel, class Image>
void read_rows(const gl::Api& g, int width, int height, GLenum type, std::vector<Pixel>& scratch,
               Image& image) {
  const auto w = static_cast<std::size_t>(width), h = static_cast<std::size_t>(height);
  scratch.resize(w * h * 4);
  g.ReadPixels(0, 0, width, height, GL_RGBA, type, scratch.data());
  image.width = width;
  image.height = height;
  image.channels = 4;
  image.pixels.resize(scratch.size());
  for (std::size_t y = 0; y < h; ++y) {
    std::memcpy(image.pixels.data() + y * w * 4, scratch.data() + (h - 1 - y) * w * 4,
                w * 4 * sizeof(Pixel));
  }
}

}  // namespace

struct Renderer::State {
  const gl::Api* gl = nullptr;
  int max_texture_size = 0;
  DriverQuirks quirks;
  FenceBudget budget;  // this frame's: scene draws fence every quirks.fence_every_triangles
  FramePlanner planner;
  ScenePass scene_pass;
  SkyPass sky_pass;
  BackgroundPass background;
  AtlasLookupPass atlas_pass;  // holds the current atlas plan's tile table
  FacePass faces;
  SkyCache sky_cache;  // RenderSettings::sky_reuse: the tiles faces.sky_texture() holds
  std::size_t sky_cache_bytes = kDefaultSkyCacheBytes;
  SpherePass sphere_pass;
  Target observed_target;     // the observer's picture before effects (or the final one)
  Target final_target;        // after the sky pass: effects, tone mapping, projections
  Target cube_face_target;    // panoramas: one observer-cube face at a time
  gl::Texture observer_cube;  // panoramas: the observer's sky as a cube map
  int observer_cube_size = 0;
  // Doppler colour table, per speed and illuminant.
  struct DopplerKey {
    double speed = -1.0, body_speed = 0.0, illuminant = 0.0;
    bool operator==(const DopplerKey&) const = default;
  };
  struct DopplerTexture {
    gl::Texture texture;
    physics::DopplerTable table;
  };
  Memo<DopplerKey, DopplerTexture> doppler;
  // Method polygon with subdivision: the scene's meshes split, per (scene upload, levels).
  struct SubdividedKey {
    std::uint64_t scene = 0;
    int levels = 0;
    std::vector<bool> meshes;  // which meshes are split (empty: all)
    bool operator==(const SubdividedKey&) const = default;
  };
  Memo<SubdividedKey, std::vector<GpuMesh>> subdivided;
  // Read-back scratch, reused between frames.
  std::vector<std::uint8_t> raw8;
  std::vector<float> rawf;

  Result<const std::vector<GpuMesh>*> polygon_meshes(const GpuScene& gpu,
                                                     const RenderSettings& settings);
  Status prepare_doppler(const View& view, const RenderSettings& settings);
  SkyPassParams sky_params(const FrameInputs& in) const;
  Status draw_observed(const FrameInputs& in, const SkyCamera& c, Frame& frame);
  Status draw_scene_directly(const FrameInputs& in, const SkyCamera& c, Frame& frame);
  Status draw_observer_cube(const FrameInputs& in, Frame& frame);
  Result<const Target*> observe(const FrameInputs& in, Frame& frame);
  std::optional<SkyFrameTiles> acquire_sky(const GpuScene& gpu, const View& view,
                                           const RenderSettings& settings, const FramePlan& plan);
  void read_back(const Target& result, const View& view, bool linear_float, Frame& frame);
};

Renderer::Renderer() : s_(std::make_unique<State>()) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;

long live_gl_objects() { return gl::live_objects(); }

const physics::SphereMesh& Renderer::sphere() const { return s_->planner.sphere(); }
std::size_t Renderer::scene_programs() const { return s_->scene_pass.variant_count(); }
std::size_t Renderer::scene_programs_compiled() const { return s_->scene_pass.variants_compiled(); }
const DriverQuirks& Renderer::quirks() const { return s_->quirks; }
void Renderer::set_quirks(const DriverQuirks& quirks) { s_->quirks = quirks; }
void Renderer::set_sky_cache_bytes(std::size_t bytes) {
  if (bytes == s_->sky_cache_bytes) return;
  s_->sky_cache_bytes = bytes;
  s_->sky_cache.set_layout({});
  s_->faces.release_sky();
}
Renderer::SkyCacheStats Renderer::sky_cache_stats() const {
  return {s_->sky_cache_bytes,         s_->faces.sky_bytes(),     s_->sky_cache.tiles_held(),
          s_->sky_cache.texels_held(), s_->sky_cache.evictions(), s_->sky_cache.repacks()};
}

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
  auto background = BackgroundPass::create(context.gl());
  if (!background) return background.error();
  r.s_->background = std::move(*background);
  auto lookup = AtlasLookupPass::create(context.gl());
  if (!lookup) return lookup.error();
  r.s_->atlas_pass = std::move(*lookup);
  return r;
}

// Method polygon with subdivision: the scene's meshes split into 4^n and uploaded, kept for the
// next frame of the same upload and level. Null: the scene's own meshes.
// Method polygon: every mesh split into 4^n. Other methods: the meshes of moving instances alone
// (straight edges between retarded vertices bend less when short), the others left empty.
Result<const std::vector<GpuMesh>*> Renderer::State::polygon_meshes(
    const GpuScene& gpu, const RenderSettings& settings) {
  const bool moving = settings.motion.any() && settings.motion.retarded;
  if (settings.polygon_subdivision == 0 || (settings.method != Method::polygon && !moving)) {
    return static_cast<const std::vector<GpuMesh>*>(nullptr);
  }
  SubdividedKey key{gpu.id, settings.polygon_subdivision, {}};
  if (settings.method != Method::polygon) {
    key.meshes.assign(gpu.scene->meshes.size(), false);
    const auto& instances = gpu.scene->instances;
    for (std::size_t k = 0; k < instances.size() && k < settings.motion.instances.size(); ++k) {
      const int m = instances[k].mesh;
      if (settings.motion.instances[k].velocity != glm::dvec3(0.0) && m >= 0 &&
          static_cast<std::size_t>(m) < key.meshes.size()) {
        key.meshes[static_cast<std::size_t>(m)] = true;
      }
    }
  }
  if (!subdivided.holds(key)) {
    subdivided.clear();
    std::vector<scene::Mesh> source = gpu.scene->meshes;
    for (std::size_t m = 0; m < key.meshes.size(); ++m) {
      if (!key.meshes[m]) source[m].primitives.clear();
    }
    auto split = scene::subdivide_meshes(source, settings.polygon_subdivision);
    if (!split) return split.error();
    std::size_t bytes = 0;
    auto uploaded = upload_meshes(*gl, *split, &bytes);
    if (!uploaded) return uploaded.error();
    subdivided.set(key, std::move(*uploaded));
  }
  return &subdivided.value();
}

Status Renderer::State::prepare_doppler(const View& view, const RenderSettings& settings) {
  const double speed = glm::length(view.velocity);
  double body = 0.0;  // the fastest moving body's speed
  for (const BodyMotion& b : settings.motion.instances)
    body = std::max(body, glm::length(b.velocity));
  const DopplerKey key{speed, body, settings.illuminant_k};
  if (doppler.holds(key)) return {};
  constexpr int kEntries = 256;
  const double g = physics::lorentz_gamma(speed);
  // D over the whole sky: from gamma (1 - beta) behind to gamma (1 + beta) ahead, times a
  // moving source's own factor, 1 / (gamma_u (1 +- u)) at most; widened a little so the ends
  // are inside the table.
  const double source = std::sqrt((1.0 + body) / (1.0 - body));
  const double d_min = std::min(0.9, g * (1.0 - speed) * 0.99 / source);
  const double d_max = std::max(1.1, g * (1.0 + speed) * 1.01 * source);
  DopplerTexture t;
  t.table = physics::make_doppler_table(physics::DopplerColorModel(settings.illuminant_k), d_min,
                                        d_max, kEntries);
  std::vector<glm::vec3> texels(static_cast<std::size_t>(kEntries) * 3);
  for (int i = 0; i < kEntries; ++i) {
    for (int k = 0; k < 3; ++k) {
      texels[static_cast<std::size_t>(k * kEntries + i)] =
          t.table.matrices[static_cast<std::size_t>(i)][k];
    }
  }
  // The texture object is kept across tables; only its contents change.
  t.texture = std::move(doppler.value().texture);
  if (!t.texture) t.texture = gl::make_texture(*gl);
  gl->BindTexture(GL_TEXTURE_2D, t.texture.id());
  gl->PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl->TexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, kEntries, 3, 0, GL_RGB, GL_FLOAT, texels.data());
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  gl->BindTexture(GL_TEXTURE_2D, 0);
  doppler.set(key, std::move(t));
  return gl::check_errors(*gl, "Doppler table upload");
}

// The sky pass's effects and tone mapping for this frame (its source is set by observe()).
SkyPassParams Renderer::State::sky_params(const FrameInputs& in) const {
  const RenderSettings& settings = in.settings;
  SkyPassParams p;
  p.view = in.plan.sky_view;
  p.effect_beta = in.view.velocity;
  p.doppler = settings.effects.doppler;
  p.searchlight = settings.effects.searchlight;
  p.source_factor = settings.motion.any() && settings.motion.retarded;
  p.exposure_scale = in.plan.float_out ? 1.0 : std::exp2(settings.exposure_ev);
  p.tonemap = in.plan.float_out ? Tonemap::none : settings.tonemap;
  if (settings.effects.doppler) {
    const DopplerTexture& d = doppler.value();
    p.doppler_table = d.texture.id();
    p.log_d_min = d.table.log_d_min;
    p.log_d_max = d.table.log_d_max;
    p.doppler_table_size = static_cast<int>(d.table.matrices.size());
  }
  return p;
}

// Methods plain and polygon: the scene itself with the camera, each vertex aberrated for
// polygon, over the background (aberrated alike).
Status Renderer::State::draw_scene_directly(const FrameInputs& in, const SkyCamera& c,
                                            Frame& frame) {
  const auto t0 = Clock::now();
  const View& view = in.view;
  gl->Disable(GL_SCISSOR_TEST);
  const glm::dvec3 beta = in.plan.method == Method::polygon ? view.velocity : glm::dvec3(0.0);
  if (auto st = background.draw(*gl, sky_pass, in.settings.background, c, beta, in.plan.clear);
      !st) {
    return st;
  }
  SceneCamera cam;
  cam.motion = &in.settings.motion;
  const glm::dmat4 world_from_camera =
      glm::translate(glm::dmat4(1.0), view.position) * glm::mat4_cast(c.orientation);
  cam.view = glm::mat4(glm::inverse(world_from_camera));
  cam.projection = glm::perspective(static_cast<float>(c.fov_y),
                                    static_cast<float>(c.width) / static_cast<float>(c.height),
                                    in.depth.x, in.depth.y);
  cam.eye = glm::vec3(view.position);
  cam.aberration_beta = glm::vec3(beta);
  if (auto st = scene_pass.draw(*gl, in.gpu, cam, in.polygon_meshes, &budget); !st) return st;
  gl->Finish();
  frame.timings.faces_render += ms_since(t0);
  return {};
}

// The observer's picture for a perspective camera into the bound framebuffer.
Status Renderer::State::draw_observed(const FrameInputs& in, const SkyCamera& c, Frame& frame) {
  const FramePlan& plan = in.plan;
  const gl::Api& g = *gl;
  if (plan.per_pixel) {
    g.Disable(GL_SCISSOR_TEST);
    if (plan.scene_rect) {
      // The background outside the scene's rectangle: the colour the atlas was cleared to.
      const physics::PixelRect& r = *plan.scene_rect;
      g.ClearColor(plan.clear.r, plan.clear.g, plan.clear.b, plan.clear.a);
      g.Clear(GL_COLOR_BUFFER_BIT);
      frame.lookup_pixels = r.area();
      if (r.empty()) return {};
      g.Enable(GL_SCISSOR_TEST);
      g.Scissor(r.x0, c.height - r.y1, r.x1 - r.x0, r.y1 - r.y0);
    } else {
      frame.lookup_pixels = static_cast<long long>(c.width) * c.height;
    }
    atlas_pass.draw(g, {.orientation = c.orientation,
                        .fov_y = c.fov_y,
                        .width = c.width,
                        .height = c.height,
                        .beta = in.view.velocity,
                        .atlas = plan.sky ? faces.sky_texture() : faces.atlas_texture(),
                        .uncovered = in.settings.uncovered_color,
                        .scene_cap = plan.atlas->scene_cap,
                        .background = plan.clear,
                        .footprint_filter = plan.sky});
    g.Disable(GL_SCISSOR_TEST);
    return {};
  }
  if (plan.method != Method::sphere && plan.method != Method::cubemap) {
    return draw_scene_directly(in, c, frame);
  }
  const glm::vec4 u = in.settings.uncovered_color;
  g.Disable(GL_SCISSOR_TEST);
  g.ClearColor(u.r, u.g, u.b, u.a);
  g.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  SphereSource source;
  source.kind = plan.method == Method::cubemap ? SphereSource::Kind::cube
                : plan.path == FacePath::atlas ? SphereSource::Kind::atlas
                                               : SphereSource::Kind::faces;
  for (int f = 0; f < physics::kFaceCount; ++f) {
    source.faces[static_cast<std::size_t>(f)] = faces.face_texture(f);
  }
  source.rects = plan.rects;
  source.cube = faces.rest_cube();
  source.atlas = faces.atlas_texture();
  source.atlas_width = faces.atlas_width();
  source.atlas_height = faces.atlas_height();
  source.plan = plan.atlas;
  source.tile_ranges = plan.tile_ranges;
  sphere_pass.draw(g, *plan.sphere, plan.sphere_version, in.settings.sphere_arrays, c, source);
  return {};
}

// Panoramas: the observer's sky into a cube map, each face a 90-degree perspective view drawn
// by the method, to be resampled into the projection with no aberration left to apply.
Status Renderer::State::draw_observer_cube(const FrameInputs& in, Frame& frame) {
  const gl::Api& g = *gl;
  const int n = in.plan.observer_cube_size;
  if (!observer_cube || observer_cube_size != n) {
    observer_cube = gl::make_texture(g);
    allocate_texture(g, GL_TEXTURE_CUBE_MAP, observer_cube.id(), GL_RGBA16F, n, n);
    observer_cube_size = n;
  }
  if (auto st = make_target(g, cube_face_target, n, n, GL_RGBA16F); !st) return st;
  for (int f = 0; f < physics::kFaceCount; ++f) {
    g.BindFramebuffer(GL_FRAMEBUFFER, cube_face_target.fbo.id());
    g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0,
                           static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f),
                           observer_cube.id(), 0);
    g.Viewport(0, 0, n, n);
    if (auto st = draw_observed(in, SkyCamera{physics::face_orientation(f), kFaceFov, n, n}, frame);
        !st) {
      return st;
    }
  }
  g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                         cube_face_target.color_texture.id(), 0);
  g.Enable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
  return {};
}

// Steps 3 and 4: the observer's picture, then the sky pass where the plan has one. Returns the
// target to read back.
Result<const Target*> Renderer::State::observe(const FrameInputs& in, Frame& frame) {
  const gl::Api& g = *gl;
  const FramePlan& plan = in.plan;
  const View& view = in.view;
  const GLenum final_format = gl_format(plan.final_format);
  SkyPassParams sky = sky_params(in);
  if (plan.method == Method::exact || plan.panorama) {
    if (plan.method == Method::exact) {
      sky.source = SkySource::cube;
      sky.texture = faces.rest_cube();
      sky.lookup_beta = view.velocity;
    } else {
      if (auto st = draw_observer_cube(in, frame); !st) return st.error();
      sky.source = SkySource::cube;
      sky.texture = observer_cube.id();
      sky.lookup_beta = glm::dvec3(0.0);
    }
    if (auto st = make_target(g, final_target, view.width, view.height, final_format); !st) {
      return st.error();
    }
    g.BindFramebuffer(GL_FRAMEBUFFER, final_target.fbo.id());
    g.Viewport(0, 0, view.width, view.height);
    g.Disable(GL_SCISSOR_TEST);
    sky_pass.draw(g, sky);
    return &final_target;
  }
  if (auto st =
          make_target(g, observed_target, view.width, view.height, gl_format(plan.work_format));
      !st) {
    return st.error();
  }
  g.BindFramebuffer(GL_FRAMEBUFFER, observed_target.fbo.id());
  g.Viewport(0, 0, view.width, view.height);
  const SkyCamera out_cam{view.orientation, view.fov_y, view.width, view.height};
  if (auto st = draw_observed(in, out_cam, frame); !st) return st.error();
  if (!plan.post) return &observed_target;
  if (auto st = make_target(g, final_target, view.width, view.height, final_format); !st) {
    return st.error();
  }
  g.BindFramebuffer(GL_FRAMEBUFFER, final_target.fbo.id());
  g.Viewport(0, 0, view.width, view.height);
  sky.source = SkySource::image;
  sky.texture = observed_target.color_texture.id();
  sky_pass.draw(g, sky);
  return &final_target;
}

// The sky grid's tiles for this frame from the cache (nullopt: render the fresh atlas: the cache
// is off or too small for the frame, or this is the first frame at its place).
std::optional<SkyFrameTiles> Renderer::State::acquire_sky(const GpuScene& gpu, const View& view,
                                                          const RenderSettings& settings,
                                                          const FramePlan& plan) {
  // Bytes a texel: RGBA16F colour, 32-bit depth, and the copy path's RGBA16F back buffer.
  const int per_texel = settings.transfer == FaceTransfer::direct ? 12 : 20;
  sky_cache.set_layout(sky_layout(sky_cache_bytes, per_texel, plan.limit));
  const SkyKey key{gpu.id, view.position, plan.clear, plan.atlas->gutter};
  if (!sky_cache.admit(key)) return std::nullopt;  // the first frame at this place: fresh
  return sky_cache.acquire(key, *plan.atlas);
}

// Reads the result back, top row first.
void Renderer::State::read_back(const Target& result, const View& view, bool linear_float,
                                Frame& frame) {
  const gl::Api& g = *gl;
  g.BindFramebuffer(GL_READ_FRAMEBUFFER, result.fbo.id());
  g.ReadBuffer(GL_COLOR_ATTACHMENT0);
  g.PixelStorei(GL_PACK_ALIGNMENT, 1);
  if (linear_float) {
    read_rows(g, view.width, view.height, GL_FLOAT, rawf, frame.linear);
  } else {
    read_rows(g, view.width, view.height, GL_UNSIGNED_BYTE, raw8, frame.srgb);
  }
  g.BindFramebuffer(GL_FRAMEBUFFER, 0);
  g.Disable(GL_FRAMEBUFFER_SRGB);
}

namespace {

// RenderSettings::doppler_channel: D of each pixel's viewing direction, rows top to bottom.
std::vector<float> doppler_channel(const physics::SkyView& sky_view, const glm::dvec3& beta) {
  const auto w = static_cast<std::size_t>(sky_view.width);
  const auto h = static_cast<std::size_t>(sky_view.height);
  std::vector<float> d(w * h, 0.0f);
  for (std::size_t y = 0; y < h; ++y) {
    for (std::size_t x = 0; x < w; ++x) {
      const auto dir = physics::sky_pixel_to_direction(
          sky_view, glm::dvec2(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5));
      if (dir) d[y * w + x] = static_cast<float>(physics::doppler_from_seen(*dir, beta));
    }
  }
  return d;
}

}  // namespace

Result<Frame> Renderer::render(const GpuScene& gpu, const View& view,
                               const RenderSettings& settings, const StopToken& stop) {
  // Moving bodies: the sky is rendered fresh (its tiles depend on the time); method plain shows
  // them where they are at the observer's time.
  if (settings.motion.any() &&
      (settings.sky_reuse || (settings.method == Method::plain) == settings.motion.retarded)) {
    RenderSettings adjusted = settings;
    adjusted.sky_reuse = false;
    adjusted.motion.retarded = settings.method != Method::plain;
    return render(gpu, view, adjusted, stop);
  }
  State& s = *s_;
  const gl::Api& gl = *s.gl;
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

  // With moving bodies the plan sees where they are seen; the depth range reaches them but keeps
  // the static scene's near plane (or less, for a body nearer than that), so that a body far
  // away does not clip what is near.
  double nearest_body = 0.0;
  const bool moving = settings.motion.any();
  const scene::Bounds bounds =
      moving ? seen_bounds(gpu, settings.motion, view.position, &nearest_body) : gpu.scene->bounds;
  glm::vec2 depth = depth_range_for(gpu.scene->bounds, glm::vec3(view.position));
  if (moving) {
    depth.y = std::max(depth.y, depth_range_for(bounds, glm::vec3(view.position)).y);
    depth.x = std::min(depth.x, std::max(1e-5f, 0.5f * static_cast<float>(nearest_body)));
  }
  const PlanInputs inputs{s.max_texture_size, bounds,
                          static_cast<long long>(gpu.scene->stats.triangles),
                          gpu.scene->background};
  auto plan = s.planner.plan(view, settings, inputs);
  if (!plan) return plan.error();
  std::optional<SkyFrameTiles> sky;
  if (plan->sky) {
    sky = s.acquire_sky(gpu, view, settings, *plan);
    if (!sky) {
      // The cache is off or too small for this frame: the fresh atlas instead.
      RenderSettings fresh = settings;
      fresh.sky_reuse = false;
      plan = s.planner.plan(view, fresh, inputs);
      if (!plan) return plan.error();
    }
  }
  auto polygon = s.polygon_meshes(gpu, settings);
  if (!polygon) return polygon.error();
  const bool all_split = settings.method == Method::polygon;
  const FrameInputs in{gpu,
                       view,
                       settings,
                       *plan,
                       depth,
                       all_split ? *polygon : nullptr,
                       all_split ? nullptr : *polygon};

  // Linear shading results are stored sRGB-encoded in 8-bit targets (or as half floats).
  gl.Enable(GL_FRAMEBUFFER_SRGB);
  // 1, 2. The rest-frame faces, each reaching its texture.
  const FaceDraw faces{gl,           gpu,      view,         settings,   *plan,           in.depth,
                       s.scene_pass, s.budget, s.background, s.sky_pass, in.moving_meshes};
  if (plan->sky) {
    if (auto st = s.faces.render_sky(faces, s.sky_cache.layout(), *sky, s.atlas_pass, &frame);
        !st) {
      s.sky_cache.abandon();
      return st.error();
    }
    s.sky_cache.commit();
  } else if (plan->path == FacePath::atlas) {
    if (auto st = s.faces.render_atlas(faces, s.atlas_pass, &frame); !st) return st.error();
  } else if (plan->path == FacePath::faces) {
    if (auto st = s.faces.render_faces(faces, &frame); !st) return st.error();
  }
  // 3, 4. The observer's picture (the sphere, the lookup, or the scene), the sky pass.
  const auto t_sphere = Clock::now();
  if (plan->sphere != nullptr) frame.tessellation = plan->sphere->tessellation;
  if (settings.effects.doppler) {
    if (auto st = s.prepare_doppler(view, settings); !st) return st.error();
  }
  auto result = s.observe(in, frame);
  if (!result) return result.error();
  gl.Finish();
  if (plan->method != Method::plain && plan->method != Method::polygon) {
    frame.timings.sphere = plan->sphere_build_ms + ms_since(t_sphere);
  } else {
    frame.timings.sphere = std::max(0.0, ms_since(t_sphere) - frame.timings.faces_render);
  }

  // Read back (not for a frame that was stopped meanwhile).
  if (s.budget.check_stop()) {
    return make_error(ErrorCode::deadline_exceeded,
                      "the render was stopped (its deadline passed or it was cancelled)");
  }
  const auto t_read = Clock::now();
  s.read_back(**result, view, settings.linear_float, frame);
  frame.timings.readback = ms_since(t_read);
  if (auto st = gl::check_errors(gl, "rendering the frame"); !st) return st.error();
  if (settings.doppler_channel) frame.doppler = doppler_channel(plan->sky_view, view.velocity);
  frame.timings.total = ms_since(t_start);
  frame.quirk_fences = s.budget.fences();
  return frame;
}

}  // namespace terrell::pipeline
