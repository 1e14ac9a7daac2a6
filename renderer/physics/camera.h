// Terrell physics: the observer's camera. A camera looks along its local -Z with local +Y up
// (glTF convention); its orientation is a unit quaternion taking camera-local axes to world
// axes, as seen in the observer frame. Pixel coordinates: x right, y down, (0, 0) the top-left
// corner of the image, pixel centres at half-integers. Angles in radians.
#pragma once

#include <cmath>
#include <optional>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "renderer/core/result.h"

namespace terrell::physics {

// glTF order [x, y, z, w] <-> glm (w, x, y, z).
glm::dquat quat_from_xyzw(const glm::dvec4& xyzw);
glm::dvec4 quat_to_xyzw(const glm::dquat& q);

// Orientation of a camera at `eye` looking at `target` with `up` as the image's up hint.
// Fails when target == eye or up is parallel to the view direction.
Result<glm::dquat> look_at_orientation(const glm::dvec3& eye, const glm::dvec3& target,
                                       const glm::dvec3& up);

// A perspective view of the observer's sky.
struct PerspectiveView {
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // camera-local -> world
  double fov_y = 1.5707963267948966;           // vertical field of view, radians
  int width = 512;
  int height = 512;
};

// World-axes viewing direction -> pixel coordinates; nullopt when it is behind the camera.
std::optional<glm::dvec2> project_to_pixel(const PerspectiveView& view, const glm::dvec3& dir);
// Pixel coordinates -> unit world-axes viewing direction through that point of the image.
glm::dvec3 pixel_to_direction(const PerspectiveView& view, const glm::dvec2& pixel);
// Pixels per radian at the image centre: (height / 2) / tan(fov_y / 2).
double pixels_per_radian(const PerspectiveView& view);

// Calls fn(x, y) at points along the border of the image grown by margin_px on every side, at
// most a pixel apart, corners included (pixel coordinates).
template <class Fn>
void for_each_border_point(const PerspectiveView& view, double margin_px, Fn&& fn) {
  const double x0 = -margin_px, y0 = -margin_px;
  const double x1 = view.width + margin_px, y1 = view.height + margin_px;
  const int nx = static_cast<int>(std::ceil(x1 - x0)), ny = static_cast<int>(std::ceil(y1 - y0));
  for (int i = 0; i <= nx; ++i) {
    const double x = x0 + (x1 - x0) * i / nx;
    fn(x, y0);
    fn(x, y1);
  }
  for (int j = 0; j <= ny; ++j) {
    const double y = y0 + (y1 - y0) * j / ny;
    fn(x0, y);
    fn(x1, y);
  }
}

}  // namespace terrell::physics
