// Terrell physics: how an output image covers the observer's sky. `perspective` is the
// pinhole camera of camera.h; `equirect` is the whole sky, longitude across (2:1), the image
// centre along the camera's -Z; `fisheye` is equidistant (angle from the axis proportional to
// the distance from the image centre). Pixel coordinates as in camera.h: x right, y down,
// (0, 0) the top-left corner, pixel centres at half-integers. Angles in radians. GLM only.
#pragma once

#include <array>
#include <optional>
#include <string>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "renderer/core/enum_names.h"
#include "renderer/core/result.h"
#include "renderer/physics/camera.h"

namespace terrell::physics {

enum class Projection { perspective, equirect, fisheye };
inline constexpr std::array<EnumName<Projection>, 3> kProjectionNames{{
    {Projection::perspective, "perspective"},
    {Projection::equirect, "equirect"},
    {Projection::fisheye, "fisheye"},
}};
Result<Projection> parse_projection(const std::string& name);
const char* to_string(Projection projection);

// An output image of the observer's sky.
struct SkyView {
  Projection projection = Projection::perspective;
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // camera-local -> world
  // perspective: vertical field of view; fisheye: the angle across the image's height
  // (pi = a hemisphere fills the height); equirect: unused.
  double fov_y = 1.5707963267948966;
  int width = 512;
  int height = 512;
};

PerspectiveView as_perspective(const SkyView& view);

// Pixel -> unit world viewing direction; nullopt outside the fisheye's disc (beyond pi from
// its axis).
std::optional<glm::dvec3> sky_pixel_to_direction(const SkyView& view, const glm::dvec2& pixel);
// Unit world viewing direction -> pixel; nullopt when the projection does not show it (behind
// a perspective camera, beyond a fisheye's disc). Equirect: every direction, longitude in
// [-pi, pi) (the seam is the image's left/right edge).
std::optional<glm::dvec2> sky_direction_to_pixel(const SkyView& view, const glm::dvec3& dir);
// Output pixels per radian of sky at the image centre (equirect: along the equator).
double sky_pixels_per_radian(const SkyView& view);

// Camera-local direction of an equirect pixel position (x, y in pixels) and back.
glm::dvec3 equirect_local_direction(double x, double y, int width, int height);

}  // namespace terrell::physics
