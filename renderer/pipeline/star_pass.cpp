// Terrell pipeline: star field points (see star_pass.h).
#include "renderer/pipeline/star_pass.h"

#include <memory>
#include <string>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "renderer/pipeline/glsl.h"

namespace terrell::pipeline {

namespace {

// The faintest star (flux 1) in one pixel of a 90-degree 512-pixel view, (2/512)^2 sr, has
// radiance 0.05: visible, well below white.
constexpr float kFluxUnit = 0.05f * (2.0f / 512.0f) * (2.0f / 512.0f);

const char* const kVertexShader = R"(
layout(location = 0) in vec3 a_direction;
layout(location = 1) in vec3 a_flux;
uniform mat4 u_view_proj;
uniform vec2 u_tan_half;
uniform vec2 u_viewport;
uniform vec3 u_beta;
uniform float u_scale;
out vec3 v_radiance;
void main() {
  vec3 n = a_direction;
  float b = length(u_beta);
  float d2 = 1.0;
  if (b > 0.0) {
    float d = (1.0 + dot(u_beta, n)) * inversesqrt(1.0 - b * b);  // D from the rest direction
    d2 = d * d;
    n = aberrate(n, u_beta, 1.0);
  }
  vec4 clip = u_view_proj * vec4(n, 1.0);
  // Solid angle of the pixel the star lands in: (pixel's extent on the image plane at unit
  // distance) / (1 + x^2 + y^2)^(3/2).
  vec2 plane = clip.xy / max(clip.w, 1e-20) * u_tan_half;
  float r2 = 1.0 + dot(plane, plane);
  float omega = 4.0 * u_tan_half.x * u_tan_half.y / (u_viewport.x * u_viewport.y) / (r2 * sqrt(r2));
  v_radiance = a_flux * u_scale / (omega * d2);
  gl_Position = vec4(clip.xy, 0.0, clip.w);
}
)";

const char* const kFragmentShader = R"(
in vec3 v_radiance;
out vec4 o_color;
void main() { o_color = vec4(v_radiance, 0.0); }
)";

}  // namespace

struct StarPass::Locations {
  GLint view_proj, tan_half, viewport, beta, scale;
};

Result<StarPass> StarPass::create(const gl::Api& gl) {
  const std::string vs = std::string(glsl::kVersion) + glsl::kAberrate + kVertexShader;
  const std::string fs = std::string(glsl::kVersion) + kFragmentShader;
  auto program = gl::make_program(gl, vs.c_str(), fs.c_str());
  if (!program) return program.error();
  StarPass pass;
  pass.program_ = std::move(*program);
  pass.vao_ = gl::make_vertex_array(gl);
  pass.buffer_ = gl::make_buffer(gl);
  auto loc = std::make_shared<Locations>();
  const GLuint p = pass.program_.id();
  loc->view_proj = gl.GetUniformLocation(p, "u_view_proj");
  loc->tan_half = gl.GetUniformLocation(p, "u_tan_half");
  loc->viewport = gl.GetUniformLocation(p, "u_viewport");
  loc->beta = gl.GetUniformLocation(p, "u_beta");
  loc->scale = gl.GetUniformLocation(p, "u_scale");
  pass.loc_ = std::move(loc);
  return pass;
}

void StarPass::set_field(const gl::Api& gl, int count, std::uint64_t seed) {
  if (count == count_ && seed == seed_) return;
  const physics::StarField field = physics::make_star_field(count, seed);
  std::vector<glm::vec3> interleaved;
  interleaved.reserve(field.directions.size() * 2);
  for (std::size_t i = 0; i < field.directions.size(); ++i) {
    interleaved.push_back(field.directions[i]);
    interleaved.push_back(field.flux[i]);
  }
  gl.BindVertexArray(vao_.id());
  gl.BindBuffer(GL_ARRAY_BUFFER, buffer_.id());
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(glm::vec3)),
                interleaved.data(), GL_STATIC_DRAW);
  const auto stride = static_cast<GLsizei>(2 * sizeof(glm::vec3));
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  gl.EnableVertexAttribArray(1);
  gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(sizeof(glm::vec3)));
  gl.BindVertexArray(0);
  gl.BindBuffer(GL_ARRAY_BUFFER, 0);
  count_ = count;
  seed_ = seed;
}

void StarPass::draw(const gl::Api& gl, const StarPassParams& p) const {
  if (count_ <= 0) return;
  const Locations& l = *loc_;
  gl.Disable(GL_DEPTH_TEST);
  gl.DepthMask(GL_FALSE);
  gl.Disable(GL_CULL_FACE);
  gl.Enable(GL_BLEND);
  gl.BlendFunc(GL_ONE, GL_ONE);
  gl.PointSize(1.0f);
  gl.UseProgram(program_.id());
  gl.UniformMatrix4fv(l.view_proj, 1, GL_FALSE, glm::value_ptr(p.view_proj));
  gl.Uniform2f(l.tan_half, p.tan_half.x, p.tan_half.y);
  gl.Uniform2f(l.viewport, p.viewport.x, p.viewport.y);
  gl.Uniform3f(l.beta, p.beta.x, p.beta.y, p.beta.z);
  gl.Uniform1f(l.scale, kFluxUnit * p.brightness);
  gl.BindVertexArray(vao_.id());
  gl.DrawArrays(GL_POINTS, 0, count_);
  gl.BindVertexArray(0);
  gl.UseProgram(0);
  gl.Disable(GL_BLEND);
  gl.DepthMask(GL_TRUE);
}

}  // namespace terrell::pipeline
