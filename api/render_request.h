// Terrell api: the render request as users give it (CLI options now, JSON bodies in the HTTP
// service), its validation against configured limits, and its resolution against a scene
// into a fully specified pipeline::View. No civetweb, no GL.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/core/result.h"
#include "renderer/pipeline/frame.h"
#include "renderer/scene/scene.h"

namespace terrell::api {

enum class ImageFormat { png, exr };
inline constexpr std::array<EnumName<ImageFormat>, 2> kImageFormatNames{{
    {ImageFormat::png, "png"},
    {ImageFormat::exr, "exr"},
}};
Result<ImageFormat> parse_format(const std::string& name);
const char* to_string(ImageFormat format);
const char* content_type(ImageFormat format);  // image/png, image/x-exr

struct ObserverRequest {
  std::optional<glm::dvec3> position;     // world, metres
  std::optional<glm::dvec4> orientation;  // unit quaternion [x, y, z, w], camera -> world
  std::optional<glm::dvec3> look_at;      // world point (instead of orientation)
  std::optional<glm::dvec3> up;           // with look_at; default +Y
  glm::dvec3 velocity{0.0};               // beta in world axes, |beta| < 1
  double time = 0.0;  // t_obs, the observer's world time (metres of light travel, c = 1)
  // A frame of a timed batch path: the observer's proper time since the path's first keyframe
  // (reported with the frame; rendering does not use it, and to_json does not write it).
  std::optional<double> proper_time;
};
// |observer.time| at most: positions stay within float's reach of metres.
inline constexpr double kMaxTime = 1e9;

struct ImageRequest {
  int width = 512;
  int height = 512;
  std::optional<double>
      fov_y;  // degrees; default: the scene camera's when its pose is used, else 90
  ImageFormat format = ImageFormat::png;
  physics::Projection projection = physics::Projection::perspective;
  double exposure = 0.0;                                 // EV; PNG only
  pipeline::Tonemap tonemap = pipeline::Tonemap::clamp;  // PNG only
  bool doppler_channel = false;                          // EXR only: a fifth channel "D"
  int png_level = 1;                    // PNG only: zlib level 0..9 (1: fast, 9: smallest)
  std::string exr_compression = "zip";  // EXR only: none, rle, zip, zips, piz, pxr24, b44, ...
};

struct RenderOptions {
  pipeline::Method method = pipeline::Method::sphere;
  int face_size = 0;     // 0 = automatic
  int tessellation = 0;  // 0 = default
  pipeline::Effects effects;
  double illuminant_k = 6500.0;
  int polygon_subdivision = 0;  // method polygon: triangles split into 4^n, n in [0, 4]
  // The rest-frame sky kept by the render worker and reused by later frames with the same
  // scene, eye position and background (pipeline::RenderSettings::sky_reuse). Off by default:
  // a frame that reuses depends on the frames before it (as close to the truth, not the same
  // bytes), and the same request must give the same bytes unless asked otherwise.
  bool sky_reuse = false;
};

// scene.background: what the sky shows behind the scene (its rest frame).
struct BackgroundRequest {
  pipeline::Background::Kind kind = pipeline::Background::Kind::scene;
  glm::dvec3 color{0.0};  // linear RGB
  // environment: the encoded equirectangular image (PNG, EXR, ... as image::decode reads),
  // from environment_base64 or from the uploaded file named `environment_file`.
  std::shared_ptr<const std::vector<std::uint8_t>> environment;
  std::string environment_file;
  int star_count = 4000;
  std::uint64_t star_seed = 1;
  double star_brightness = 1.0;
};

// scene.motions[k]: node `node` (its name) or `node_index` (its index in the file) moves with
// `velocity`, overriding its TERRELL_motion; velocity 0 stops it.
struct MotionRequest {
  std::string node;
  int node_index = -1;
  glm::dvec3 velocity{0.0};
};
inline constexpr std::size_t kMaxMotions = 256;

struct RenderRequest {
  ObserverRequest observer;
  ImageRequest image;
  RenderOptions render;
  BackgroundRequest background;
  std::vector<MotionRequest> motions;
};

struct Limits {
  int max_image_dimension = 8192;
  long long max_image_pixels = 4096LL * 4096LL;
  int max_face_size = pipeline::kMaxFaceSize;
  int max_tessellation = 512;
  long long max_environment_pixels = 8192LL * 4096LL;
  int max_stars = 1000000;
};

// Checks every field; the error names the field ("image.width", "observer.velocity").
Status validate(const RenderRequest& request, const Limits& limits = {});

// The request's moving bodies against the scene: per instance, the velocity of the moving node
// it is under (the file's TERRELL_motion, overridden by scene.motions) and that node's origin;
// the observer's time. Errors name the field: a node that does not exist or is not in the
// chosen scene, a motion on a node under another moving node, a node named twice.
Result<pipeline::SceneMotion> resolve_motion(const RenderRequest& request,
                                             const scene::Scene& scene);

// Fills what the request leaves open from the scene: the first scene camera's pose, else a
// pose outside the bounds that frames the scene, looking at its centre. Given values win.
Result<pipeline::View> resolve_view(const RenderRequest& request, const scene::Scene& scene);

}  // namespace terrell::api
