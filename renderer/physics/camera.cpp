// Terrell physics: observer camera (see camera.h).
#include "renderer/physics/camera.h"

#include <cmath>

namespace terrell::physics {

glm::dquat quat_from_xyzw(const glm::dvec4& xyzw) {
  return glm::normalize(glm::dquat(xyzw.w, xyzw.x, xyzw.y, xyzw.z));
}

glm::dvec4 quat_to_xyzw(const glm::dquat& q) { return {q.x, q.y, q.z, q.w}; }

Result<glm::dquat> look_at_orientation(const glm::dvec3& eye, const glm::dvec3& target,
                                       const glm::dvec3& up) {
  const glm::dvec3 d = target - eye;
  if (!(glm::length(d) > 0.0)) {
    return make_error(ErrorCode::invalid_argument, "look_at must differ from position",
                      "observer.look_at");
  }
  const glm::dvec3 back = -glm::normalize(d);  // camera +Z
  const glm::dvec3 right = glm::cross(up, back);
  if (!(glm::length(right) > 1e-9 * glm::length(up))) {
    return make_error(ErrorCode::invalid_argument,
                      "up must not be zero or parallel to the viewing direction", "observer.up");
  }
  const glm::dvec3 x = glm::normalize(right);
  const glm::dvec3 y = glm::cross(back, x);
  const glm::dmat3 m(x, y, back);  // columns: camera axes in world
  return glm::normalize(glm::quat_cast(m));
}

std::optional<glm::dvec2> project_to_pixel(const PerspectiveView& view, const glm::dvec3& dir) {
  const glm::dvec3 local = glm::conjugate(view.orientation) * dir;
  if (!(local.z < 0.0)) return std::nullopt;
  const double t = std::tan(0.5 * view.fov_y);
  const double aspect = static_cast<double>(view.width) / view.height;
  const double ndc_x = (local.x / -local.z) / (t * aspect);
  const double ndc_y = (local.y / -local.z) / t;
  return glm::dvec2(0.5 * (ndc_x + 1.0) * view.width, 0.5 * (1.0 - ndc_y) * view.height);
}

glm::dvec3 pixel_to_direction(const PerspectiveView& view, const glm::dvec2& pixel) {
  const double t = std::tan(0.5 * view.fov_y);
  const double aspect = static_cast<double>(view.width) / view.height;
  const double ndc_x = 2.0 * pixel.x / view.width - 1.0;
  const double ndc_y = 1.0 - 2.0 * pixel.y / view.height;
  const glm::dvec3 local(ndc_x * t * aspect, ndc_y * t, -1.0);
  return glm::normalize(view.orientation * local);
}

double pixels_per_radian(const PerspectiveView& view) {
  return 0.5 * view.height / std::tan(0.5 * view.fov_y);
}

}  // namespace terrell::physics
