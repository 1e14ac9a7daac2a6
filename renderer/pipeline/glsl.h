// Terrell pipeline: GLSL shared by the shaders (scene, sky, stars, atlas lookup): the version
// line, the aberration map of physics/relativity.cpp, so that every pass bends light the same
// way, and the full-screen triangle.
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

// A vertex shader for one triangle covering the viewport, from gl_VertexID alone (draw 3
// vertices with any vertex array bound): the full-screen passes (sky, atlas lookup).
inline constexpr const char* kFullScreenTriangle = R"(
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

}  // namespace terrell::pipeline::glsl
