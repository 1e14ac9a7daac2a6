// Terrell GL tests: measures on frames (see sky_measures.h).
#include "tests/gl/sky_measures.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "renderer/physics/doppler_color.h"
#include "renderer/physics/relativity.h"

namespace terrell::testing {

glm::dvec2 measured_centroid(const image::Image8& img, const glm::dvec2& around, int radius,
                             double* mass) {
  glm::dvec2 sum(0.0);
  double w = 0.0;
  for (int y = static_cast<int>(around.y) - radius; y <= static_cast<int>(around.y) + radius; ++y) {
    for (int x = static_cast<int>(around.x) - radius; x <= static_cast<int>(around.x) + radius;
         ++x) {
      if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
      const double v =
          static_cast<double>(image::srgb_to_linear(img.row(y)[x * img.channels + 1] / 255.0f));
      sum += v * glm::dvec2(x + 0.5, y + 0.5);
      w += v;
    }
  }
  *mass = w;
  return w > 0 ? sum / w : glm::dvec2(-1.0);
}

std::vector<glm::dvec3> sky_edge_points(const image::ImageF& img, const physics::SkyView& sky) {
  auto value = [&](int x, int y) {
    return static_cast<double>(img.pixels[(static_cast<std::size_t>(y) * img.width + x) *
                                              static_cast<std::size_t>(img.channels) +
                                          1]);
  };
  std::vector<glm::dvec3> edge;
  auto add = [&](const glm::dvec2& p) {
    if (auto d = physics::sky_pixel_to_direction(sky, p)) edge.push_back(*d);
  };
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x + 1 < img.width; ++x) {
      const double a = value(x, y), b = value(x + 1, y);
      if ((a - 0.5) * (b - 0.5) < 0.0) add({x + 0.5 + (0.5 - a) / (b - a), y + 0.5});
    }
  }
  for (int x = 0; x < img.width; ++x) {
    for (int y = 0; y + 1 < img.height; ++y) {
      const double a = value(x, y), b = value(x, y + 1);
      if ((a - 0.5) * (b - 0.5) < 0.0) add({x + 0.5, y + 0.5 + (0.5 - a) / (b - a)});
    }
  }
  return edge;
}

SkyCircle fit_sky_circle(const std::vector<glm::dvec3>& points) {
  SkyCircle out;
  if (points.empty()) return out;
  glm::dvec3 mean(0.0);
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  glm::dmat3 cov(0.0);
  for (const auto& p : points) cov += glm::outerProduct(p - mean, p - mean);
  cov += glm::dmat3(1e-18);
  const glm::dmat3 inv = glm::inverse(cov);
  glm::dvec3 c = glm::normalize(mean);
  for (int i = 0; i < 100; ++i) c = glm::normalize(inv * c);  // inverse power iteration
  if (glm::dot(c, mean) < 0.0) c = -c;
  double sum = 0.0;
  for (const auto& p : points) sum += physics::angle_between(p, c);
  out.centre = c;
  out.rho = sum / static_cast<double>(points.size());
  double sum2 = 0.0;
  for (const auto& p : points) {
    const double e = physics::angle_between(p, c) - out.rho;
    sum2 += e * e;
    out.worst = std::max(out.worst, std::abs(e));
  }
  out.rms = std::sqrt(sum2 / static_cast<double>(points.size()));
  return out;
}

glm::dvec2 coverage_centroid(const physics::PerspectiveView& view, const glm::dvec2& around,
                             int radius, const std::function<bool(const glm::dvec3&)>& covered) {
  glm::dvec2 sum(0.0);
  double weight = 0.0;
  for (int y = static_cast<int>(around.y) - radius; y <= static_cast<int>(around.y) + radius; ++y) {
    for (int x = static_cast<int>(around.x) - radius; x <= static_cast<int>(around.x) + radius;
         ++x) {
      for (int sy = 0; sy < 8; ++sy) {
        for (int sx = 0; sx < 8; ++sx) {
          const glm::dvec2 p(x + (sx + 0.5) / 8.0, y + (sy + 0.5) / 8.0);
          if (covered(physics::pixel_to_direction(view, p))) {
            sum += p;
            weight += 1.0;
          }
        }
      }
    }
  }
  return weight > 0 ? sum / weight : glm::dvec2(-1.0);
}

SkyCircle aberrated_circle(const glm::dvec3& centre, double rho, const glm::dvec3& beta) {
  const glm::dvec3 axis = glm::normalize(glm::cross(centre, glm::normalize(beta)));
  const glm::dvec3 p0 = physics::aberrate_to_observer(glm::angleAxis(rho, axis) * centre, beta);
  const glm::dvec3 p1 = physics::aberrate_to_observer(glm::angleAxis(-rho, axis) * centre, beta);
  SkyCircle out;
  out.centre = glm::normalize(p0 + p1);
  out.rho = 0.5 * physics::angle_between(p0, p1);
  return out;
}

glm::dvec2 uv_of_rgb(const float* rgb) {
  return physics::cie1960_uv(physics::xyz_from_linear_srgb(glm::dvec3(
      static_cast<double>(rgb[0]), static_cast<double>(rgb[1]), static_cast<double>(rgb[2]))));
}

glm::dvec2 uv_of_blackbody(double t) {
  return physics::cie1960_uv(physics::xyz_of([&](double l) { return physics::planck(l, t); }));
}

}  // namespace terrell::testing
