// Terrell physics: a procedural star field for scene.background = stars. Stars are points at
// infinity in the scene's rest frame, each a blackbody of its own temperature, so aberration
// crowds them ahead and the Doppler and searchlight effects show on them like on any other
// radiance. Deterministic for a seed on every platform (own generator, no <random>
// distributions). GLM only.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace terrell::physics {

struct StarField {
  std::vector<glm::vec3> directions;  // unit, world axes, rest frame
  // Linear sRGB "flux" of each star: the colour of a blackbody at its temperature with
  // luminance 1, times its relative brightness (faintest 1, brightest 1000); the renderer turns
  // it into radiance by dividing by the solid angle of the point it draws.
  std::vector<glm::vec3> flux;
  std::vector<float> temperature_k;
};

// `count` stars, directions uniform on the sphere, temperatures 2500-12000 K, brightness from
// the number counts of a uniform Euclidean population (N(> f) ~ f^-1.5), capped at 1000.
StarField make_star_field(int count, std::uint64_t seed);

// Linear sRGB of a blackbody at temperature_k, scaled to luminance Y = 1.
glm::dvec3 blackbody_rgb(double temperature_k);

}  // namespace terrell::physics
