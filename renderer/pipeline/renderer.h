// Terrell pipeline: the relativistic frame. Method `sphere` is Weiskopf's texture-based
// relativistic rendering (IEEE Visualization 1999):
//   1. the static scene is rendered normally six times, 90 degrees each, into the faces of a
//      cube around the eye (an off-screen back buffer), each copied to its own 2D texture
//      with glCopyTexSubImage2D;
//   2. a tessellated sphere around the eye carries texture coordinates from the inverse
//      aberration map (physics/sphere_mesh.h), rebuilt only when velocity or tessellation
//      change;
//   3. the sphere is drawn from its centre with the observer's orientation and field of view,
//      with OpenGL 1.1-style calls only (fixed-function texturing, client vertex arrays).
// Method `plain` draws the scene once with the observer's camera and no relativity: the
// reference for beta = 0 and the baseline for the relativistic overhead.
// One Renderer per context; it keeps its render targets and sphere between frames.
#pragma once

#include <array>
#include <memory>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "renderer/context/context.h"
#include "renderer/core/result.h"
#include "renderer/image/image.h"
#include "renderer/physics/sphere_mesh.h"
#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/scene_pass.h"

namespace terrell::pipeline {

enum class Method { sphere, plain };

// How each rendered face reaches its texture: `copy` renders into an off-screen back buffer and
// copies it with glCopyTexSubImage2D (the paper's); `direct` attaches the face texture to the
// framebuffer and renders into it (no copy).
enum class FaceTransfer { copy, direct };
// Where the sphere's vertices come from when it is drawn: `client` arrays handed over each
// frame (the paper's OpenGL 1.1 path); `buffers`, vertex and index buffers uploaded once per
// sphere rebuild (the same fixed-function draw, sourcing from GL buffer objects).
enum class SphereArrays { client, buffers };
Result<Method> parse_method(const std::string& name);
const char* to_string(Method method);

// The observer and the picture, fully resolved (no defaults left).
struct View {
  glm::dvec3 position{0.0};                    // world, rest frame, metres
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // camera-local -> world axes, observer frame
  glm::dvec3 velocity{0.0};                    // beta, world axes, |beta| < 1
  int width = 512;
  int height = 512;
  double fov_y = 1.5707963267948966;           // radians
};

struct RenderSettings {
  Method method = Method::sphere;
  int face_size = 0;     // texels per edge of every face; 0 = per face from the 1/D rule
  int tessellation = 0;  // sphere grid cells per face edge, all faces; 0 = adaptive per face
  bool linear_float = false;  // true: linear half-float targets and an ImageF (for EXR)
  // Render (and copy) only the rectangle of each face that some output pixel samples, from
  // physics::plan_face_footprints plus a probe cell and a texel of margin; faces no output
  // pixel sees are neither rendered nor drawn. Off: all six faces whole (the paper's).
  bool footprint = true;
  FaceTransfer transfer = FaceTransfer::copy;
  SphereArrays sphere_arrays = SphereArrays::buffers;
  // Face resolution for the 1/D rule (face_size = 0): texels per output pixel where the face
  // is most magnified; 1 keeps every output pixel its own texel, 0.5 halves each face's edge.
  double face_texels_per_pixel = 1.0;
  // Colour of output pixels the sphere does not cover (there should be none; tests use a
  // sentinel to find holes). Linear RGBA.
  glm::vec4 uncovered_color{0.0f, 0.0f, 0.0f, 1.0f};
};

// Adaptive tessellation (the default) aims each face's interpolation error at this many output
// pixels; chosen by measurement (README, "Sphere tessellation") to stay under half a pixel.
inline constexpr double kTessellationTargetPx = 0.25;
inline constexpr int kMaxAdaptiveCells = 512;
inline constexpr int kMaxFaceSize = 4096;


// Per-stage wall-clock times of one frame in milliseconds, each stage closed by glFinish so
// that GL work is charged to the stage that issued it (the paper's Table 1 portions).
struct StageTimings {
  double faces_render = 0;    // normal rendering of the cube faces (or the plain frame)
  double faces_transfer = 0;  // frame buffer -> texture copies
  double sphere = 0;          // sphere coordinates (when rebuilt) + drawing the sphere
  double readback = 0;        // glReadPixels into memory
  double encode = 0;          // PNG / EXR encoding (filled by the caller that encodes)
  double total = 0;
};

struct Frame {
  int width = 0, height = 0;
  bool is_float = false;
  image::Image8 srgb;    // when !is_float: sRGB-encoded RGBA8
  image::ImageF linear;  // when is_float: linear RGBA float
  StageTimings timings;
  int face_size = 0;     // the largest face's edge, texels
  int tessellation = 0;  // the largest cell count of any face
  // Method sphere: each face's edge in texels, how many faces were rendered and how many
  // texels (rectangles, summed) were rendered and transferred.
  std::array<int, 6> face_sizes{};
  int faces_rendered = 0;
  long long texels_rendered = 0;
};

class Renderer {
 public:
  // The context must be current on the calling thread for every call.
  static Result<Renderer> create(const context::Context& context);
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  ~Renderer();

  Result<Frame> render(const GpuScene& scene, const View& view, const RenderSettings& settings);

  // The sphere last used (for tests and for the interpolation-error report).
  const physics::SphereMesh& sphere() const;

 private:
  Renderer();
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace terrell::pipeline
