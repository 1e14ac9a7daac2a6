// Terrell pipeline: the sky pass (see sky_pass.h).
#include "renderer/pipeline/sky_pass.h"

#include <cmath>
#include <memory>
#include <string>

#include <glm/gtc/type_ptr.hpp>

#include "renderer/pipeline/glsl.h"

namespace terrell::pipeline {

namespace {

const char* const kFragmentShader = R"(
out vec4 o_color;
uniform vec2 u_size;           // viewport, pixels
uniform int u_projection;      // 0 perspective, 1 equirect, 2 fisheye
uniform mat3 u_camera;         // camera-local -> world
uniform vec2 u_tan_half;       // perspective: tan of half the field of view, x and y
uniform float u_fisheye_ppr;   // fisheye: pixels per radian
uniform int u_source;          // 0 cube, 1 image, 2 equirect
uniform samplerCube u_cube;
uniform sampler2D u_image;
uniform vec3 u_lookup_beta;
uniform vec3 u_effect_beta;
uniform bool u_doppler;
uniform bool u_searchlight;
uniform bool u_source_factor;
uniform sampler2D u_table;
uniform vec3 u_table_range;    // log D min, log D max, entries
uniform float u_exposure;
uniform int u_tonemap;         // 0 none, 1 clamp, 2 reinhard, 3 aces
uniform vec4 u_outside;

const float PI = 3.14159265358979;

bool pixel_direction(vec2 p, out vec3 dir) {
  vec3 local;
  if (u_projection == 0) {
    vec2 ndc = 2.0 * p / u_size - 1.0;
    local = normalize(vec3(ndc * u_tan_half, -1.0));
  } else if (u_projection == 1) {
    float lon = (p.x / u_size.x - 0.5) * 2.0 * PI;
    float lat = (p.y / u_size.y - 0.5) * PI;
    local = vec3(sin(lon) * cos(lat), sin(lat), -cos(lon) * cos(lat));
  } else {
    vec2 d = p - 0.5 * u_size;
    float r = length(d);
    float theta = r / u_fisheye_ppr;
    if (theta > PI) return false;
    vec2 xy = r > 0.0 ? d / r * sin(theta) : vec2(0.0);
    local = vec3(xy, -cos(theta));
  }
  dir = normalize(u_camera * local);
  return true;
}

vec3 tonemap(vec3 c) {
  if (u_tonemap == 2) return c / (1.0 + c);
  if (u_tonemap == 3) return clamp(c * (2.51 * c + 0.03) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);
  if (u_tonemap == 1) return clamp(c, 0.0, 1.0);
  return c;
}

void main() {
  vec3 seen;
  if (!pixel_direction(gl_FragCoord.xy, seen)) { o_color = u_outside; return; }
  vec4 c;
  if (u_source == 1) {
    c = texelFetch(u_image, ivec2(gl_FragCoord.xy), 0);
  } else {
    vec3 rest = aberrate(seen, u_lookup_beta, -1.0);
    if (u_source == 0) {
      c = texture(u_cube, rest);
    } else {
      vec3 e = rest;  // environment axes are world axes
      vec2 uv = vec2(atan(e.x, -e.z) / (2.0 * PI) + 0.5, 0.5 + asin(clamp(e.y, -1.0, 1.0)) / PI);
      // Longitude jumps by 1 at the seam, so its screen derivative does there; a second
      // longitude with its jump on the opposite side gives the smaller derivative.
      float lon2 = atan(e.x, e.z) / (2.0 * PI);
      vec2 dx = dFdx(uv), dy = dFdy(uv);
      float dx2 = dFdx(lon2), dy2 = dFdy(lon2);
      if (abs(dx2) < abs(dx.x)) dx.x = dx2;
      if (abs(dy2) < abs(dy.x)) dy.x = dy2;
      c = textureGrad(u_image, uv, dx, dy);
    }
  }
  if (u_doppler || u_searchlight) {
    float b = length(u_effect_beta);
    float g = inversesqrt(1.0 - b * b);
    float d = 1.0 / (g * (1.0 - dot(u_effect_beta, seen)));
    if (u_source_factor) d *= c.a;
    if (u_doppler) {
      float s = clamp((log(d) - u_table_range.x) / max(u_table_range.y - u_table_range.x, 1e-9), 0.0, 1.0);
      float x = (s * (u_table_range.z - 1.0) + 0.5) / u_table_range.z;
      mat3 m = mat3(texture(u_table, vec2(x, 0.5 / 3.0)).rgb, texture(u_table, vec2(x, 1.5 / 3.0)).rgb,
                    texture(u_table, vec2(x, 2.5 / 3.0)).rgb);
      c.rgb = m * c.rgb;
    }
    if (u_searchlight) c.rgb *= (d * d) * (d * d);
  }
  c.rgb *= u_exposure;
  if (u_tonemap != 0) c = vec4(tonemap(max(c.rgb, vec3(0.0))), 1.0);
  o_color = c;
}
)";

}  // namespace

struct SkyPass::Locations {
  GLint size, projection, camera, tan_half, fisheye_ppr, source, cube, image, lookup_beta,
      effect_beta, doppler, searchlight, source_factor, table, table_range, exposure, tonemap,
      outside;
};

Result<SkyPass> SkyPass::create(const gl::Api& gl) {
  const std::string vs = std::string(glsl::kVersion) + glsl::kFullScreenTriangle;
  const std::string fs = std::string(glsl::kVersion) + glsl::kAberrate + kFragmentShader;
  auto program = gl::make_program(gl, vs.c_str(), fs.c_str());
  if (!program) return program.error();
  SkyPass pass;
  pass.program_ = std::move(*program);
  pass.vao_ = gl::make_vertex_array(gl);
  auto loc = std::make_shared<Locations>();
  const GLuint p = pass.program_.id();
  auto u = [&](const char* name) { return gl.GetUniformLocation(p, name); };
  loc->size = u("u_size");
  loc->projection = u("u_projection");
  loc->camera = u("u_camera");
  loc->tan_half = u("u_tan_half");
  loc->fisheye_ppr = u("u_fisheye_ppr");
  loc->source = u("u_source");
  loc->cube = u("u_cube");
  loc->image = u("u_image");
  loc->lookup_beta = u("u_lookup_beta");
  loc->effect_beta = u("u_effect_beta");
  loc->doppler = u("u_doppler");
  loc->searchlight = u("u_searchlight");
  loc->source_factor = u("u_source_factor");
  loc->table = u("u_table");
  loc->table_range = u("u_table_range");
  loc->exposure = u("u_exposure");
  loc->tonemap = u("u_tonemap");
  loc->outside = u("u_outside");
  pass.loc_ = std::move(loc);
  return pass;
}

void SkyPass::draw(const gl::Api& gl, const SkyPassParams& p) const {
  const Locations& l = *loc_;
  GLint viewport[4] = {0, 0, 0, 0};
  gl.GetIntegerv(GL_VIEWPORT, viewport);
  gl.Disable(GL_DEPTH_TEST);
  gl.DepthMask(GL_FALSE);
  gl.Disable(GL_BLEND);
  gl.Disable(GL_CULL_FACE);
  gl.UseProgram(program_.id());
  gl.Uniform2f(l.size, static_cast<float>(viewport[2]), static_cast<float>(viewport[3]));
  const int projection = p.view.projection == physics::Projection::perspective ? 0
                         : p.view.projection == physics::Projection::equirect  ? 1
                                                                               : 2;
  gl.Uniform1i(l.projection, projection);
  const glm::mat3 camera(glm::mat3_cast(glm::quat(p.view.orientation)));
  gl.UniformMatrix3fv(l.camera, 1, GL_FALSE, glm::value_ptr(camera));
  const double t = std::tan(0.5 * p.view.fov_y);
  const double aspect = static_cast<double>(p.view.width) / p.view.height;
  gl.Uniform2f(l.tan_half, static_cast<float>(t * aspect), static_cast<float>(t));
  gl.Uniform1f(l.fisheye_ppr, static_cast<float>(physics::sky_pixels_per_radian(p.view)));
  const int source = p.source == SkySource::cube ? 0 : p.source == SkySource::image ? 1 : 2;
  gl.Uniform1i(l.source, source);
  // Units: 0 the 2D source, 1 the cube map, 2 the Doppler table (samplers of different
  // types must not share a unit).
  gl.ActiveTexture(p.source == SkySource::cube ? GL_TEXTURE1 : GL_TEXTURE0);
  gl.BindTexture(p.source == SkySource::cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D, p.texture);
  gl.Uniform1i(l.image, 0);
  gl.Uniform1i(l.cube, 1);
  const glm::vec3 lb(p.lookup_beta), eb(p.effect_beta);
  gl.Uniform3f(l.lookup_beta, lb.x, lb.y, lb.z);
  gl.Uniform3f(l.effect_beta, eb.x, eb.y, eb.z);
  gl.Uniform1i(l.doppler, p.doppler ? 1 : 0);
  gl.Uniform1i(l.searchlight, p.searchlight ? 1 : 0);
  gl.Uniform1i(l.source_factor, p.source_factor ? 1 : 0);
  gl.ActiveTexture(GL_TEXTURE2);
  gl.BindTexture(GL_TEXTURE_2D, p.doppler_table);
  gl.Uniform1i(l.table, 2);
  gl.Uniform3f(l.table_range, static_cast<float>(p.log_d_min), static_cast<float>(p.log_d_max),
               static_cast<float>(std::max(p.doppler_table_size, 1)));
  gl.Uniform1f(l.exposure, static_cast<float>(p.exposure_scale));
  const int tonemap = p.tonemap == Tonemap::none       ? 0
                      : p.tonemap == Tonemap::clamp    ? 1
                      : p.tonemap == Tonemap::reinhard ? 2
                                                       : 3;
  gl.Uniform1i(l.tonemap, tonemap);
  gl.Uniform4f(l.outside, p.outside_color.r, p.outside_color.g, p.outside_color.b,
               p.outside_color.a);
  gl.BindVertexArray(vao_.id());
  gl.DrawArrays(GL_TRIANGLES, 0, 3);
  gl.BindVertexArray(0);
  gl.UseProgram(0);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.ActiveTexture(GL_TEXTURE1);
  gl.BindTexture(GL_TEXTURE_CUBE_MAP, 0);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.DepthMask(GL_TRUE);
}

}  // namespace terrell::pipeline
