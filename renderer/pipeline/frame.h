// Terrell pipeline: what a frame is, as plain data: the method and its options, the observer's
// view, the effects and background, the settings, the per-stage timings and the frame read
// back. GL-free: the api and the service include this header; only the pipeline's own
// implementation (renderer.h's Renderer behind a pimpl, the passes) touches GL.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "renderer/core/enum_names.h"
#include "renderer/core/result.h"
#include "renderer/image/image.h"
#include "renderer/physics/projection.h"

namespace terrell::pipeline {

enum class Method { sphere, cubemap, exact, polygon, plain };
inline constexpr std::array<EnumName<Method>, 5> kMethodNames{{
    {Method::sphere, "sphere"},
    {Method::cubemap, "cubemap"},
    {Method::exact, "exact"},
    {Method::polygon, "polygon"},
    {Method::plain, "plain"},
}};
inline Result<Method> parse_method(const std::string& name) {
  return parse_enum(kMethodNames, name, "method", "render.method");
}
inline const char* to_string(Method method) { return enum_name(kMethodNames, method); }

// Tone mapping of 8-bit output; `none` (linear values out) is what float output gets and is
// not a name users give.
enum class Tonemap { none, clamp, reinhard, aces };
inline constexpr std::array<EnumName<Tonemap>, 3> kTonemapNames{{
    {Tonemap::clamp, "clamp"},
    {Tonemap::reinhard, "reinhard"},
    {Tonemap::aces, "aces"},
}};
inline Result<Tonemap> parse_tonemap(const std::string& name) {
  return parse_enum(kTonemapNames, name, "tonemap", "image.tonemap");
}
inline const char* to_string(Tonemap tonemap) { return enum_name(kTonemapNames, tonemap, "none"); }

// How each rendered face reaches its texture: `copy` renders into an off-screen back buffer and
// copies it with glCopyTexSubImage2D (the paper's); `direct` attaches the face texture to the
// framebuffer and renders into it (no copy).
enum class FaceTransfer { copy, direct };
// Where the sphere's vertices come from when it is drawn: `client` arrays handed over each
// frame (the paper's OpenGL 1.1 path); `buffers`, vertex and index buffers uploaded once per
// sphere rebuild (the same fixed-function draw, sourcing from GL buffer objects).
enum class SphereArrays { client, buffers };
// How the rest-frame faces are laid out when the 1/D rule sizes them (face_size = 0, method
// sphere, perspective output, a plain background colour): `atlas` cuts each face into tiles
// sized for their own magnification and packs the seen ones into one texture
// (physics/face_atlas.h); `faces` gives each face one texture sized for its most magnified
// point. Uniform faces (face_size > 0), the other methods, panoramas, environment and star
// backgrounds use `faces`.
enum class FaceLayout { faces, atlas };
// How the atlas (layout atlas) reaches the output: `per_pixel` maps each output pixel's
// direction to the rest frame exactly and looks its tile up (AtlasLookupPass: no triangles, no
// interpolation error); `triangles`, the paper's textured sphere drawn tile by tile. An explicit
// tessellation (> 0) draws the sphere.
enum class AtlasLookup { per_pixel, triangles };
// How the atlas cuts each face into tiles (physics::FaceAtlasOptions::adaptive): `adaptive`, a
// k-d tree of halvings wherever a cut saves more texels than a tile costs (per-pixel lookup
// only); `uniform`, T x T tiles for the best T per face (what the triangles always use).
enum class AtlasSplit { adaptive, uniform };

// The observer and the picture, fully resolved (no defaults left).
struct View {
  glm::dvec3 position{0.0};                    // world, rest frame, metres
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // camera-local -> world axes, observer frame
  glm::dvec3 velocity{0.0};                    // beta, world axes, |beta| < 1
  int width = 512;
  int height = 512;
  double fov_y = 1.5707963267948966;  // radians (fisheye: the angle across the height)
  physics::Projection projection = physics::Projection::perspective;
};

// Moving bodies (physics/motion.h): per instance of the scene (scene::Scene::instances), the
// velocity of the body it belongs to and that body's origin at world time 0; the observer is
// the event (time, View::position). Empty `instances`: every body at rest.
struct BodyMotion {
  glm::dvec3 velocity{0.0};  // u, world axes, c = 1; 0: at rest
  glm::dvec3 origin{0.0};    // world, at time 0: the contraction is about it
};
struct SceneMotion {
  double time = 0.0;  // t_obs, metres of light travel
  std::vector<BodyMotion> instances;
  // false (method plain): bodies drawn where they are at `time`, neither delayed nor contracted.
  bool retarded = true;
  bool any() const {
    for (const BodyMotion& b : instances) {
      if (b.velocity != glm::dvec3(0.0)) return true;
    }
    return false;
  }
};

struct Effects {
  bool doppler = false;      // colour shift (physics/doppler_color.h)
  bool searchlight = false;  // radiance times D^4
};

// What the sky shows where the scene has no geometry, in the scene's rest frame.
struct Background {
  enum class Kind { scene, color, environment, stars };
  Kind kind = Kind::scene;  // scene: the scene's own background colour
  glm::vec3 color{0.0f};    // color: linear RGB
  // environment: an equirectangular image (linear RGBA, longitude across, the image centre
  // toward world -Z, +Y up), uploaded once per distinct image.
  std::shared_ptr<const image::ImageF> environment;
  int star_count = 4000;  // stars
  std::uint64_t star_seed = 1;
  float star_brightness = 1.0f;
};

struct RenderSettings {
  Method method = Method::sphere;
  int face_size = 0;          // texels per edge of every face; 0 = per face from the 1/D rule
  int tessellation = 0;       // sphere grid cells per face edge, all faces; 0 = adaptive per face
  bool linear_float = false;  // true: linear half-float targets and an ImageF (for EXR)
  // Render (and copy) only the rectangle of each face that some output pixel samples, from
  // physics::plan_face_footprints plus a probe cell and a texel of margin; faces no output
  // pixel sees are neither rendered nor drawn. Off: all six faces whole (the paper's).
  bool footprint = true;
  // Direct by default: it renders the same pixels as the copy (a test checks) without the
  // copy's cost; `copy` is the paper's path.
  FaceTransfer transfer = FaceTransfer::direct;
  SphereArrays sphere_arrays = SphereArrays::buffers;
  FaceLayout layout = FaceLayout::atlas;
  AtlasLookup atlas_lookup = AtlasLookup::per_pixel;
  AtlasSplit atlas_split = AtlasSplit::adaptive;
  // Layout atlas, per-pixel lookup, a scene seen from outside its bounding box: the plan drops
  // the tiles through which no pixel can see the box (physics/direction_cap.h: the box's cap of
  // rest directions; FaceAtlasOptions::scene_cap), and the lookup shades only the output
  // rectangle of that cap, aberrated, clearing the rest to the background colour, which is
  // what those pixels would have shown. Off: every seen tile rendered, every pixel looked up.
  bool scene_footprint = true;
  // Face resolution for the 1/D rule (face_size = 0): texels per output pixel where the face
  // is most magnified; 1 keeps every output pixel its own texel, 0.5 halves each face's edge.
  double face_texels_per_pixel = 1.0;
  Effects effects;
  double illuminant_k = 6500.0;      // Doppler: the blackbody temperature the scene is lit by
  double exposure_ev = 0.0;          // 8-bit output only: radiance times 2^EV before tone mapping
  Tonemap tonemap = Tonemap::clamp;  // 8-bit output only; float output stays linear
  bool doppler_channel = false;      // float output: Frame::doppler holds D per pixel
  Background background;
  // Method polygon: each triangle split into 4^n before its vertices are aberrated (0..4).
  int polygon_subdivision = 0;
  // Layout atlas with the per-pixel lookup: the rest-frame sky on a fixed grid of tiles at
  // power-of-two levels (physics/sky_tiles.h), kept by the renderer between frames and reused by
  // later frames with the same scene, eye position and background (pipeline/sky_cache.h), so
  // a velocity sweep or a pan at one place renders few tiles per frame. Off by default (the
  // API's render.sky_reuse too): a frame that reuses depends on the frames before it.
  bool sky_reuse = false;
  // Moving bodies drawn where the eye sees them (light-travel delay, contraction) with their own
  // Doppler factor; a frame with any moving body renders its sky fresh (sky_reuse is ignored).
  SceneMotion motion;
  // Colour of output pixels the sphere does not cover (there should be none; tests use a
  // sentinel to find holes). Linear RGBA.
  glm::vec4 uncovered_color{0.0f, 0.0f, 0.0f, 1.0f};
};

// The ranges RenderSettings are validated against (by the api's request validation and again
// by the frame plan, which the CLI and tests reach directly).
inline constexpr double kMaxExposureEv = 64.0;     // exposure_ev in [-64, 64]
inline constexpr double kMinIlluminantK = 1000.0;  // illuminant_k in [1000, 40000] K
inline constexpr double kMaxIlluminantK = 40000.0;
inline constexpr int kMaxPolygonSubdivision = 4;  // polygon_subdivision in [0, 4]
inline constexpr double kMaxFaceTexelsPerPixel = 16.0;
// "[lo, hi]" with the limits as %g prints them, for the messages that name a range.
inline std::string range_text(double lo, double hi) {
  char text[64];
  std::snprintf(text, sizeof text, "[%g, %g]", lo, hi);
  return text;
}  // face_texels_per_pixel in (0, 16]

// Adaptive tessellation (the default) aims each face's interpolation error at this many output
// pixels; chosen by measurement (docs/design/tessellation.md) to stay under half a
// pixel.
inline constexpr double kTessellationTargetPx = 0.25;
inline constexpr int kMaxAdaptiveCells = 512;
inline constexpr int kMaxFaceSize = 4096;
// Layout atlas: what one more tile costs against texels, for the planner's choice of tiles per
// face: a fixed part (the scene pass's state and draw calls, the sphere's draw call) plus a
// part per scene triangle (vertex work repeated per tile). Measured on llvmpipe
// (docs/design/renderer.md).
inline constexpr double kAtlasTileCostTexels = 1024.0;
inline constexpr double kAtlasTileCostPerTriangle = 1.0;

// Per-stage wall-clock times of one frame in milliseconds, each stage closed by glFinish so
// that GL work is charged to the stage that issued it (the paper's Table 1 portions).
struct StageTimings {
  double faces_render = 0;    // normal rendering of the cube faces (or the plain frame)
  double faces_transfer = 0;  // frame buffer -> texture copies
  double sphere = 0;          // sphere coordinates (when rebuilt) + drawing the sphere
  double readback = 0;        // glReadPixels into memory
  double encode = 0;          // PNG / EXR encoding (filled by the caller that encodes)
  double total = 0;

  StageTimings& operator+=(const StageTimings& t) {  // sums over frames (batch totals)
    faces_render += t.faces_render;
    faces_transfer += t.faces_transfer;
    sphere += t.sphere;
    readback += t.readback;
    encode += t.encode;
    total += t.total;
    return *this;
  }
};

// The atlas tiles frames drew: rendered for them, and held from earlier frames by the sky cache
// (RenderSettings::sky_reuse); sums over frames for batches.
struct TileCounts {
  bool sky_cache = false;  // the frame (any of the frames) went through the sky cache
  long long rendered = 0;
  long long reused = 0;
  TileCounts& operator+=(const TileCounts& t) {
    sky_cache = sky_cache || t.sky_cache;
    rendered += t.rendered;
    reused += t.reused;
    return *this;
  }
};

struct Frame {
  int width = 0, height = 0;
  bool is_float = false;
  image::Image8 srgb;    // when !is_float: sRGB-encoded RGBA8
  image::ImageF linear;  // when is_float: linear RGBA float
  StageTimings timings;
  int face_size = 0;     // the largest face's edge (layout atlas: the atlas's), texels
  int tessellation = 0;  // the largest cell count of any face
  // Method sphere: each face's edge in texels, how many faces were rendered and how many
  // texels (rectangles, summed) were rendered and transferred.
  std::array<int, 6> face_sizes{};
  int faces_rendered = 0;
  long long texels_rendered = 0;
  int tiles_rendered = 0;  // layout atlas: tiles rendered (one scene draw each)
  // RenderSettings::sky_reuse: whether the frame's tiles came through the worker's sky cache,
  // and how many of them were held from earlier frames (not rendered for this one).
  bool sky_cached = false;
  int tiles_reused = 0;
  // Per-pixel atlas lookup: output pixels looked up (RenderSettings::scene_footprint: those in
  // the scene's rectangle); 0 when the frame has no per-pixel lookup.
  long long lookup_pixels = 0;
  int quirk_fences = 0;  // fences placed by DriverQuirks::fence_every_triangles
  // RenderSettings::doppler_channel: the Doppler factor D of each pixel's viewing direction,
  // rows top to bottom (0 where the projection shows no sky).
  std::vector<float> doppler;
};

}  // namespace terrell::pipeline
