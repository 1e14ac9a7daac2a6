// Terrell pipeline: GLSL shared by the shaders (scene, sky, stars): the version line and the
// aberration map of physics/relativity.cpp, so that every pass bends light the same way.
#pragma once

namespace terrell::pipeline::glsl {

inline constexpr const char* kVersion = "#version 330 core\n";

// aberrate(n, beta, +1): rest-frame viewing direction -> the observer's; -1: the inverse.
// n_out = normalize(gamma (n_par + s b) b_hat + n_perp), as aberrate() in relativity.cpp.
inline constexpr const char* kAberrate = R"(
vec3 aberrate(vec3 n, vec3 beta, float s) {
  float b = length(beta);
  if (b == 0.0) return n;
  vec3 e = beta / b;
  float np = dot(n, e);
  float g = inversesqrt(1.0 - b * b);
  return normalize(g * (np + s * b) * e + (n - np * e));
}
)";

}  // namespace terrell::pipeline::glsl
