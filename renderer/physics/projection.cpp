// Terrell physics: output projections (see projection.h).
#include "renderer/physics/projection.h"

#include <cmath>

namespace terrell::physics {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

Result<Projection> parse_projection(const std::string& name) {
  return parse_enum(kProjectionNames, name, "projection", "image.projection");
}

const char* to_string(Projection projection) { return enum_name(kProjectionNames, projection); }

PerspectiveView as_perspective(const SkyView& view) {
  PerspectiveView p;
  p.orientation = view.orientation;
  p.fov_y = view.fov_y;
  p.width = view.width;
  p.height = view.height;
  return p;
}

glm::dvec3 equirect_local_direction(double x, double y, int width, int height) {
  const double lon = (x / width - 0.5) * 2.0 * kPi;  // 0 at the centre, + to the right
  const double lat = (0.5 - y / height) * kPi;       // + up
  return {std::sin(lon) * std::cos(lat), std::sin(lat), -std::cos(lon) * std::cos(lat)};
}

std::optional<glm::dvec3> sky_pixel_to_direction(const SkyView& view, const glm::dvec2& pixel) {
  switch (view.projection) {
    case Projection::perspective: return pixel_to_direction(as_perspective(view), pixel);
    case Projection::equirect:
      return glm::normalize(view.orientation *
                            equirect_local_direction(pixel.x, pixel.y, view.width, view.height));
    case Projection::fisheye: {
      const double ppr = sky_pixels_per_radian(view);
      const double dx = pixel.x - 0.5 * view.width, dy = 0.5 * view.height - pixel.y;
      const double r = std::hypot(dx, dy);
      const double theta = r / ppr;
      if (theta > kPi) return std::nullopt;
      const double s = r > 0.0 ? std::sin(theta) / r : 0.0;
      const glm::dvec3 local(dx * s, dy * s, -std::cos(theta));
      return glm::normalize(view.orientation * local);
    }
  }
  return std::nullopt;
}

std::optional<glm::dvec2> sky_direction_to_pixel(const SkyView& view, const glm::dvec3& dir) {
  switch (view.projection) {
    case Projection::perspective: return project_to_pixel(as_perspective(view), dir);
    case Projection::equirect: {
      const glm::dvec3 l = glm::conjugate(view.orientation) * dir;
      const double lon = std::atan2(l.x, -l.z);
      const double lat = std::atan2(l.y, std::hypot(l.x, l.z));
      return glm::dvec2((lon / (2.0 * kPi) + 0.5) * view.width, (0.5 - lat / kPi) * view.height);
    }
    case Projection::fisheye: {
      const glm::dvec3 l = glm::conjugate(view.orientation) * dir;
      const double rho = std::hypot(l.x, l.y);
      const double theta = std::atan2(rho, -l.z);
      const double r = theta * sky_pixels_per_radian(view);
      const double cx = rho > 0.0 ? l.x / rho : 0.0, cy = rho > 0.0 ? l.y / rho : 0.0;
      return glm::dvec2(0.5 * view.width + r * cx, 0.5 * view.height - r * cy);
    }
  }
  return std::nullopt;
}

double sky_pixels_per_radian(const SkyView& view) {
  switch (view.projection) {
    case Projection::perspective: return pixels_per_radian(as_perspective(view));
    case Projection::equirect: return view.width / (2.0 * kPi);
    case Projection::fisheye: return view.height / view.fov_y;
  }
  return 1.0;
}

}  // namespace terrell::physics
