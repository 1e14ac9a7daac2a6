// Terrell api: render request validation and resolution (see render_request.h).
#include "api/render_request.h"

#include <cmath>
#include <string>

#include "renderer/image/image.h"
#include "renderer/physics/camera.h"
#include "renderer/physics/relativity.h"

namespace terrell::api {

Result<ImageFormat> parse_format(const std::string& name) {
  return parse_enum(kImageFormatNames, name, "format", "image.format");
}

const char* to_string(ImageFormat format) { return enum_name(kImageFormatNames, format); }
const char* content_type(ImageFormat format) {
  return format == ImageFormat::png ? "image/png" : "image/x-exr";
}

namespace {

bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

Status bad(const std::string& field, const std::string& message) {
  return make_error(ErrorCode::invalid_argument, field + " " + message, field);
}

}  // namespace

Status validate(const RenderRequest& r, const Limits& limits) {
  const ObserverRequest& o = r.observer;
  if (o.position && !finite(*o.position)) return bad("observer.position", "must be finite");
  if (o.orientation) {
    const glm::dvec4 q = *o.orientation;
    if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w))) {
      return bad("observer.orientation", "must be finite");
    }
    if (std::abs(glm::length(q) - 1.0) > 1e-3) {
      return bad("observer.orientation", "must be a unit quaternion [x, y, z, w] (length " +
                                             std::to_string(glm::length(q)) + ")");
    }
    if (o.look_at) return bad("observer.look_at", "cannot be given together with orientation");
  }
  if (o.look_at && !finite(*o.look_at)) return bad("observer.look_at", "must be finite");
  if (o.up) {
    if (!finite(*o.up) || glm::length(*o.up) == 0.0)
      return bad("observer.up", "must be a finite non-zero vector");
    if (!o.look_at) return bad("observer.up", "needs observer.look_at");
  }
  if (auto st = physics::validate_velocity(o.velocity, "observer.velocity"); !st) return st;
  if (!(std::abs(o.time) <= kMaxTime)) {
    return bad("observer.time", "must be finite, within +-1e9 m of light travel (3.3 s)");
  }
  if (r.motions.size() > kMaxMotions) {
    return make_error(ErrorCode::limit_exceeded,
                      "scene.motions may list at most " + std::to_string(kMaxMotions) + " nodes",
                      "scene.motions");
  }
  for (std::size_t k = 0; k < r.motions.size(); ++k) {
    const std::string field = "scene.motions[" + std::to_string(k) + "].velocity";
    if (auto st = physics::validate_velocity(r.motions[k].velocity, field.c_str()); !st) return st;
  }

  const ImageRequest& im = r.image;
  if (im.width < 1 || im.width > limits.max_image_dimension) {
    return bad("image.width", "must be in [1, " + std::to_string(limits.max_image_dimension) +
                                  "] (got " + std::to_string(im.width) + ")");
  }
  if (im.height < 1 || im.height > limits.max_image_dimension) {
    return bad("image.height", "must be in [1, " + std::to_string(limits.max_image_dimension) +
                                   "] (got " + std::to_string(im.height) + ")");
  }
  if (static_cast<long long>(im.width) * im.height > limits.max_image_pixels) {
    return make_error(ErrorCode::limit_exceeded,
                      "image.width x image.height must be at most " +
                          std::to_string(limits.max_image_pixels) + " pixels",
                      "image.width");
  }
  if (im.projection == physics::Projection::fisheye) {
    if (im.fov_y && !(std::isfinite(*im.fov_y) && *im.fov_y > 0.0 && *im.fov_y <= 360.0)) {
      return bad("image.fov_y", "must be in (0, 360] degrees for a fisheye");
    }
  } else if (im.fov_y && !(std::isfinite(*im.fov_y) && *im.fov_y > 0.0 && *im.fov_y < 179.0)) {
    return bad("image.fov_y", "must be in (0, 179) degrees");
  }
  if (im.projection == physics::Projection::equirect && im.width != 2 * im.height) {
    return bad("image.width", "must be twice image.height for an equirect image (got " +
                                  std::to_string(im.width) + "x" + std::to_string(im.height) + ")");
  }
  if (!(std::isfinite(im.exposure) && std::abs(im.exposure) <= pipeline::kMaxExposureEv)) {
    return bad("image.exposure",
               "must be in " +
                   pipeline::range_text(-pipeline::kMaxExposureEv, pipeline::kMaxExposureEv) +
                   " EV");
  }
  if (im.doppler_channel && im.format != ImageFormat::exr) {
    return bad("image.doppler_channel", "needs image.format \"exr\"");
  }
  if (im.png_level < 0 || im.png_level > 9) {
    return bad("image.png_level",
               "must be a zlib level in [0, 9] (got " + std::to_string(im.png_level) + ")");
  }
  if (!image::is_exr_compression(im.exr_compression)) {
    return bad("image.exr_compression",
               "must be one of none, rle, zip, zips, piz, pxr24, b44, b44a, dwaa, dwab (got \"" +
                   im.exr_compression.substr(0, 32) + "\")");
  }
  if (!(std::isfinite(r.render.illuminant_k) &&
        r.render.illuminant_k >= pipeline::kMinIlluminantK &&
        r.render.illuminant_k <= pipeline::kMaxIlluminantK)) {
    return bad("render.illuminant_k",
               "must be in " +
                   pipeline::range_text(pipeline::kMinIlluminantK, pipeline::kMaxIlluminantK) +
                   " K");
  }
  if (r.render.polygon_subdivision < 0 ||
      r.render.polygon_subdivision > pipeline::kMaxPolygonSubdivision) {
    return bad("render.polygon_subdivision",
               "must be in " + pipeline::range_text(0, pipeline::kMaxPolygonSubdivision) +
                   " (got " + std::to_string(r.render.polygon_subdivision) + ")");
  }
  if (r.render.polygon_subdivision > 0 && r.render.method != pipeline::Method::polygon &&
      r.motions.empty()) {
    return bad("render.polygon_subdivision",
               "needs render.method \"polygon\", or scene.motions (other methods split the "
               "triangles of moving bodies)");
  }
  if (r.render.method == pipeline::Method::plain &&
      (r.render.effects.doppler || r.render.effects.searchlight)) {
    return bad("render.effects", "need a relativistic method (the plain method has no motion)");
  }
  const BackgroundRequest& bg = r.background;
  using Kind = pipeline::Background::Kind;
  if (bg.kind == Kind::color &&
      !(finite(bg.color) && bg.color.r >= 0.0 && bg.color.g >= 0.0 && bg.color.b >= 0.0)) {
    return bad("scene.background.color", "must be finite and non-negative (linear RGB)");
  }
  if (bg.kind == Kind::stars) {
    if (bg.star_count < 0 || bg.star_count > limits.max_stars) {
      return make_error(
          ErrorCode::limit_exceeded,
          "scene.background.stars.count must be in [0, " + std::to_string(limits.max_stars) + "]",
          "scene.background.stars.count");
    }
    if (!(std::isfinite(bg.star_brightness) && bg.star_brightness >= 0.0 &&
          bg.star_brightness <= 1e6)) {
      return bad("scene.background.stars.brightness", "must be in [0, 1e6]");
    }
  }
  if (bg.kind == Kind::environment && (!bg.environment || bg.environment->empty())) {
    return bad("scene.background.environment",
               bg.environment_file.empty()
                   ? "is empty"
                   : "names '" + bg.environment_file + "', which is not among the uploaded files");
  }
  if (r.render.face_size != 0 &&
      (r.render.face_size < 16 || r.render.face_size > limits.max_face_size)) {
    return bad("render.face_size", "must be 0 (automatic) or in [16, " +
                                       std::to_string(limits.max_face_size) + "] (got " +
                                       std::to_string(r.render.face_size) + ")");
  }
  if (r.render.tessellation != 0 &&
      (r.render.tessellation < 1 || r.render.tessellation > limits.max_tessellation)) {
    return bad("render.tessellation", "must be 0 (default) or in [1, " +
                                          std::to_string(limits.max_tessellation) + "] (got " +
                                          std::to_string(r.render.tessellation) + ")");
  }
  return {};
}

Result<pipeline::View> resolve_view(const RenderRequest& r, const scene::Scene& scene) {
  pipeline::View v;
  v.width = r.image.width;
  v.height = r.image.height;
  v.velocity = r.observer.velocity;
  const scene::Camera* cam = scene.cameras.empty() ? nullptr : &scene.cameras.front();
  v.projection = r.image.projection;
  const double default_fov = r.image.projection == physics::Projection::fisheye ? 180.0
                             : (cam != nullptr && cam->perspective && !r.observer.position)
                                 ? glm::degrees(static_cast<double>(cam->yfov))
                                 : 90.0;
  v.fov_y = glm::radians(r.image.fov_y.value_or(default_fov));

  const glm::dvec3 centre =
      scene.bounds.empty ? glm::dvec3(0.0) : glm::dvec3(scene.bounds.center());
  if (r.observer.position) {
    v.position = *r.observer.position;
  } else if (cam != nullptr) {
    v.position = glm::dvec3(cam->position);
  } else {
    // Outside the bounds, far enough that the bounding sphere fits the vertical field of
    // view, from the front (+Z) and a little above.
    const double radius =
        scene.bounds.empty ? 1.0 : std::max(1e-3, static_cast<double>(scene.bounds.radius()));
    const double distance = 1.1 * radius / std::sin(0.5 * std::min(v.fov_y, glm::radians(120.0)));
    v.position = centre + distance * glm::normalize(glm::dvec3(0.0, 0.35, 1.0));
  }

  if (r.observer.orientation) {
    v.orientation = physics::quat_from_xyzw(*r.observer.orientation);
  } else if (r.observer.look_at) {
    auto q = physics::look_at_orientation(v.position, *r.observer.look_at,
                                          r.observer.up.value_or(glm::dvec3(0, 1, 0)));
    if (!q) return q.error();
    v.orientation = *q;
  } else if (cam != nullptr) {
    v.orientation = physics::quat_from_xyzw(glm::dvec4(cam->orientation));
  } else if (glm::length(centre - v.position) > 1e-9) {
    auto q = physics::look_at_orientation(v.position, centre, glm::dvec3(0, 1, 0));
    v.orientation = q ? *q : glm::dquat(1, 0, 0, 0);  // straight up/down: keep the identity
  }
  return v;
}

}  // namespace terrell::api
