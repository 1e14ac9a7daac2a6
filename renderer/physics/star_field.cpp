// Terrell physics: procedural star field (see star_field.h).
#include "renderer/physics/star_field.h"

#include <algorithm>
#include <cmath>

#include "renderer/physics/doppler_color.h"

namespace terrell::physics {

namespace {

// splitmix64: small, fast, the same sequence everywhere.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in (0, 1].
  double unit() { return (static_cast<double>(next() >> 11) + 1.0) * 0x1.0p-53; }
};

}  // namespace

glm::dvec3 blackbody_rgb(double temperature_k) {
  const glm::dvec3 xyz = xyz_of([&](double l) { return planck(l, temperature_k); });
  return linear_srgb_from_xyz(xyz / xyz.y);
}

StarField make_star_field(int count, std::uint64_t seed) {
  StarField field;
  if (count <= 0) return field;
  const auto n = static_cast<std::size_t>(count);
  field.directions.reserve(n);
  field.flux.reserve(n);
  field.temperature_k.reserve(n);
  // Colours from a table over temperature (the spectral integral per star would be slow).
  constexpr int kTable = 96;
  constexpr double kTMin = 2500.0, kTMax = 12000.0;
  std::vector<glm::dvec3> table;
  for (int i = 0; i < kTable; ++i) {
    table.push_back(blackbody_rgb(kTMin + (kTMax - kTMin) * i / (kTable - 1)));
  }
  SplitMix64 rng{seed};
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 2.0 * rng.unit() - 1.0;
    const double phi = 2.0 * 3.14159265358979323846 * rng.unit();
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    field.directions.emplace_back(
        glm::normalize(glm::dvec3(r * std::cos(phi), r * std::sin(phi), z)));
    // Cooler stars are more common: temperature skewed toward the low end.
    const double t = kTMin + (kTMax - kTMin) * std::pow(rng.unit(), 1.8);
    const double x = (t - kTMin) / (kTMax - kTMin) * (kTable - 1);
    const int k = std::min(static_cast<int>(x), kTable - 2);
    const glm::dvec3 rgb =
        glm::mix(table[static_cast<std::size_t>(k)], table[static_cast<std::size_t>(k) + 1], x - k);
    // N(> f) ~ f^-1.5: f = u^(-1/1.5) for u uniform in (0, 1].
    const double brightness = std::min(1000.0, std::pow(rng.unit(), -1.0 / 1.5));
    field.flux.emplace_back(glm::max(rgb, glm::dvec3(0.0)) * brightness);
    field.temperature_k.push_back(static_cast<float>(t));
  }
  return field;
}

}  // namespace terrell::physics
