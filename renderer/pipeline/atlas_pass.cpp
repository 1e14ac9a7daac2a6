// Terrell pipeline: the face atlas looked up per output pixel (see atlas_pass.h).
#include "renderer/pipeline/atlas_pass.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <glm/gtc/constants.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "renderer/pipeline/glsl.h"

namespace terrell::pipeline {

namespace {

// The table texture: a texel per probe cell, N = kAtlasProbeCells wide, N rows a face.
constexpr int kTableWidth = physics::kAtlasProbeCells;
constexpr int kTableHeight = physics::kAtlasProbeCells * physics::kFaceCount;

const char* const kFragmentShader = R"(
out vec4 o_color;
uniform vec2 u_size;        // viewport, pixels
uniform mat3 u_camera;      // camera-local -> world
uniform vec2 u_tan_half;    // tan of half the field of view, x and y
uniform vec3 u_beta;        // the observer's velocity
uniform sampler2D u_atlas;
uniform sampler2D u_table;  // texel (c, face N + r): probe cell (c, r)'s tile's atlas
                            // transform; x <= 0: no tile
uniform vec4 u_uncovered;
#ifdef SCENE_CAP
uniform vec3 u_cap_axis;     // the scene's cap of rest directions (unit axis)
uniform float u_cap_chord2;  // its radius as a squared chord, 4 sin^2(r / 2)
uniform vec4 u_background;   // outside the cap
#endif

#ifdef FOOTPRINT
// (m, s m, t m) of direction n on face f (the bases of physics/cube.cpp, as main() selects).
vec3 face_mst(vec3 n, int f) {
  if (f == 0) return vec3(n.x, -n.z, -n.y);
  if (f == 1) return vec3(-n.x, n.z, -n.y);
  if (f == 2) return vec3(n.y, n.x, n.z);
  if (f == 3) return vec3(-n.y, n.x, -n.z);
  if (f == 4) return vec3(n.z, n.x, -n.y);
  return vec3(-n.z, -n.x, -n.y);
}
// The step of the face coordinates (s, t) on face f, at mst = face_mst(n, f), for a step dn of
// the direction: s = mst.y / mst.x, so ds = (dmst.y - s dmst.x) / mst.x (likewise t).
vec2 face_step(vec3 mst, vec3 dn, int f) {
  vec3 d = face_mst(dn, f);
  return (d.yz - (mst.yz / mst.x) * d.x) / mst.x;
}
#endif
// physics::atlas_tile_index on the probe grid: N equi-angular cells an edge, boundaries at
// tan(pi/4 (2k/N - 1)).
const int N = PROBE_CELLS;
int cell_index(float s) {
  return clamp(int(floor((atan(s) * 1.2732395447351628 + 1.0) * (0.5 * float(N)))), 0, N - 1);
}

void main() {
  vec2 ndc = 2.0 * gl_FragCoord.xy / u_size - 1.0;
  vec3 seen = normalize(u_camera * vec3(ndc * u_tan_half, -1.0));
  vec3 n = aberrate(seen, u_beta, -1.0);
  // physics::direction_to_face (ties broken the same way) and the face's (s, t): the bases of
  // physics/cube.cpp (GL cube-map faces) as selects, m the component along the face's axis.
  vec3 a = abs(n);
  int f;
  vec3 mst;  // (m, s m, t m)
  if (a.x >= a.y && a.x >= a.z) {
    f = n.x >= 0.0 ? 0 : 1;
    mst = n.x >= 0.0 ? vec3(n.x, -n.z, -n.y) : vec3(-n.x, n.z, -n.y);
  } else if (a.y >= a.z) {
    f = n.y >= 0.0 ? 2 : 3;
    mst = n.y >= 0.0 ? vec3(n.y, n.x, n.z) : vec3(-n.y, n.x, -n.z);
  } else {
    f = n.z >= 0.0 ? 4 : 5;
    mst = n.z >= 0.0 ? vec3(n.z, n.x, -n.y) : vec3(-n.z, -n.x, -n.y);
  }
  float s = mst.y / mst.x, t = mst.z / mst.x;
  vec4 xf = texelFetch(u_table, ivec2(cell_index(s), f * N + cell_index(t)), 0);
#ifdef SCENE_CAP
  vec3 off = n - u_cap_axis;  // a chord, not an angle: exact enough in float for small caps
  if (dot(off, off) > u_cap_chord2) {
    o_color = u_background;
    return;
  }
#endif
  if (xf.x <= 0.0) {
    o_color = u_uncovered;
  } else {
    vec2 uv = 0.5 * vec2(s, t) + 0.5;
    vec2 at = vec2(xf.x * uv.x + xf.y, xf.z * uv.y + xf.w);
#ifdef FOOTPRINT
    // Where the tile holds more texels than the pixel spans (minified: a tile sized for its
    // most magnified point, or kept from a frame that needed more), one bilinear tap aliases:
    // average four taps over the pixel's footprint (from its neighbours' (s, t), exactly). The
    // taps sit at +-k pixel along both of the pixel's axes, k chosen so that the taps and the
    // bilinear kernel (variance 1 / (6 span^2) pixel^2 at `span` texels a pixel) together have
    // the variance of a one-pixel box, 1/12: none at sqrt(2) texels a pixel or fewer, where one
    // bilinear tap already spans the pixel. No tap lies more than a texel from the pixel's own,
    // so that reads stay inside the tile's gutter (physics::kSkyGutter).
    // The direction is continuous across faces (s and t are not): its step to the next pixel
    // (the quad's derivatives), taken onto this pixel's face.
    vec2 per_st = 0.5 * vec2(xf.x, xf.z);  // atlas units per unit of s and t
    vec2 ax = face_step(mst, dFdx(n), f) * per_st;
    vec2 ay = face_step(mst, dFdy(n), f) * per_st;
    vec2 texels = vec2(textureSize(u_atlas, 0));
    float span = max(length(ax * texels), length(ay * texels));
    float k2 = 1.0 / 12.0 - 1.0 / (6.0 * span * span);
    if (k2 > 0.0) {
      float k = sqrt(k2);
      vec2 p = k * (ax + ay), q = k * (ax - ay);
      p *= min(1.0, 1.0 / max(length(p * texels), 1e-6));
      q *= min(1.0, 1.0 / max(length(q * texels), 1e-6));
      o_color = 0.25 * (textureLod(u_atlas, at + p, 0.0) + textureLod(u_atlas, at + q, 0.0) +
                        textureLod(u_atlas, at - q, 0.0) + textureLod(u_atlas, at - p, 0.0));
      return;
    }
#endif
    o_color = textureLod(u_atlas, at, 0.0);
  }
}
)";

}  // namespace

struct AtlasLookupPass::Locations {
  GLint size, camera, tan_half, beta, atlas, table, uncovered, cap_axis, cap_chord2, background;
};

Result<AtlasLookupPass> AtlasLookupPass::create(const gl::Api& gl) {
  AtlasLookupPass pass;
  auto loc = std::make_shared<std::array<Locations, kVariants>>();
  // Four variants: without the scene-cap test (llvmpipe pays for a branch everywhere, taken or
  // not) and with it; each with one bilinear tap, or with the footprint filter.
  for (std::size_t k = 0; k < kVariants; ++k) {
    const std::string vs = std::string(glsl::kVersion) + glsl::kFullScreenTriangle;
    const std::string fs = std::string(glsl::kVersion) + ((k & 1) ? "#define SCENE_CAP\n" : "") +
                           ((k & 2) ? "#define FOOTPRINT\n" : "") + "#define PROBE_CELLS " +
                           std::to_string(physics::kAtlasProbeCells) + "\n" + glsl::kAberrate +
                           kFragmentShader;
    auto program = gl::make_program(gl, vs.c_str(), fs.c_str());
    if (!program) return program.error();
    pass.programs_[k] = std::move(*program);
    Locations& l = (*loc)[k];
    const GLuint p = pass.programs_[k].id();
    auto u = [&](const char* name) { return gl.GetUniformLocation(p, name); };
    l.size = u("u_size");
    l.camera = u("u_camera");
    l.tan_half = u("u_tan_half");
    l.beta = u("u_beta");
    l.atlas = u("u_atlas");
    l.table = u("u_table");
    l.uncovered = u("u_uncovered");
    l.cap_axis = u("u_cap_axis");
    l.cap_chord2 = u("u_cap_chord2");
    l.background = u("u_background");
    gl.UseProgram(p);
    gl.Uniform1i(l.atlas, 0);
    gl.Uniform1i(l.table, 1);
    gl.UseProgram(0);
  }
  pass.vao_ = gl::make_vertex_array(gl);
  pass.table_ = gl::make_texture(gl);
  // The table: RGBA32F, a texel per probe cell, fetched exactly; the layout of
  // physics::atlas_cell_tiles.
  gl.BindTexture(GL_TEXTURE_2D, pass.table_.id());
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, kTableWidth, kTableHeight, 0, GL_RGBA, GL_FLOAT,
                nullptr);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  pass.loc_ = std::move(loc);
  if (auto st = gl::check_errors(gl, "atlas lookup set-up"); !st) return st.error();
  return pass;
}

void AtlasLookupPass::set_tiles(const gl::Api& gl, const physics::FaceAtlas& atlas, int atlas_width,
                                int atlas_height) {
  std::vector<glm::vec4> transforms(atlas.tiles.size());
  for (std::size_t k = 0; k < atlas.tiles.size(); ++k) {
    transforms[k] = glm::vec4(
        physics::atlas_uv_transform(atlas.tiles[k], atlas.gutter, atlas_width, atlas_height));
  }
  const std::vector<int> cells = physics::atlas_cell_tiles(atlas);
  std::vector<glm::vec4> table(cells.size(), glm::vec4(0.0f));
  for (std::size_t c = 0; c < cells.size(); ++c) {
    if (cells[c] >= 0) table[c] = transforms[static_cast<std::size_t>(cells[c])];
  }
  gl.BindTexture(GL_TEXTURE_2D, table_.id());
  gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, kTableWidth, kTableHeight, GL_RGBA, GL_FLOAT,
                   table.data());
  gl.BindTexture(GL_TEXTURE_2D, 0);
}

void AtlasLookupPass::draw(const gl::Api& gl, const AtlasLookupParams& p) const {
  const std::size_t variant = (p.scene_cap ? 1 : 0) + (p.footprint_filter ? 2 : 0);
  const Locations& l = (*loc_)[variant];
  gl.Disable(GL_DEPTH_TEST);
  gl.DepthMask(GL_FALSE);
  gl.Disable(GL_BLEND);
  gl.Disable(GL_CULL_FACE);
  gl.UseProgram(programs_[variant].id());
  gl.Uniform2f(l.size, static_cast<float>(p.width), static_cast<float>(p.height));
  const glm::mat3 camera(glm::mat3_cast(glm::quat(p.orientation)));
  gl.UniformMatrix3fv(l.camera, 1, GL_FALSE, glm::value_ptr(camera));
  const double t = std::tan(0.5 * p.fov_y);
  const double aspect = static_cast<double>(p.width) / p.height;
  gl.Uniform2f(l.tan_half, static_cast<float>(t * aspect), static_cast<float>(t));
  const glm::vec3 beta(p.beta);
  gl.Uniform3fv(l.beta, 1, glm::value_ptr(beta));
  gl.Uniform4fv(l.uncovered, 1, glm::value_ptr(p.uncovered));
  if (p.scene_cap) {
    const glm::vec3 cap_axis(p.scene_cap->axis);
    // A chord of 2 (radius pi) holds every direction.
    const double chord = 2.0 * std::sin(0.5 * std::min(p.scene_cap->radius, glm::pi<double>()));
    gl.Uniform3fv(l.cap_axis, 1, glm::value_ptr(cap_axis));
    gl.Uniform1f(l.cap_chord2, static_cast<float>(chord * chord));
    gl.Uniform4fv(l.background, 1, glm::value_ptr(p.background));
  }
  gl.ActiveTexture(GL_TEXTURE1);
  gl.BindTexture(GL_TEXTURE_2D, table_.id());
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, p.atlas);
  gl.BindVertexArray(vao_.id());
  gl.DrawArrays(GL_TRIANGLES, 0, 3);
  gl.BindVertexArray(0);
  gl.UseProgram(0);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.ActiveTexture(GL_TEXTURE1);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.DepthMask(GL_TRUE);
}

}  // namespace terrell::pipeline
