// Terrell pipeline: scene shading (see scene_pass.h).
#include "renderer/pipeline/scene_pass.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "renderer/physics/frustum.h"
#include "renderer/physics/motion.h"
#include "renderer/pipeline/glsl.h"

namespace terrell::pipeline {

namespace {

constexpr int kMaxLights = 8;
constexpr int kTextureSlots = 5;  // base colour, metallic-roughness, normal, occlusion, emissive

// Both stages are compiled once per variant (ScenePass::Variant): the #defines in front say
// which of glTF's features a material and primitive use. llvmpipe runs both sides of a branch
// for every pixel, so one shader that branches on uniforms would pay for every feature.
//   ABERRATE          method polygon: vertices drawn where the observer sees them
//   MOVING            the instance moves (SceneCamera::motion): contracted, drawn at the
//                     retarded position, alpha = the source's Doppler factor
//   UNLIT             KHR_materials_unlit
//   ALPHA_MODE        0 opaque, 1 mask, 2 blend
//   HAS_NORMALS, HAS_TANGENTS, HAS_COLORS   vertex attributes present
//   TEXn, TEXn_COORD  texture slot n is bound, and the expression for its coordinates
//                     (n: 0 base colour, 1 metallic-roughness, 2 normal, 3 occlusion, 4 emissive)
//   LIGHTS            the light calls, one per punctual light, with constant indices
const char* const kVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_tangent;
layout(location = 3) in vec2 a_uv0;
layout(location = 4) in vec2 a_uv1;
layout(location = 5) in vec4 a_color;
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform mat4 u_view_proj;
uniform vec3 u_eye;
uniform vec3 u_aberration_beta;  // method polygon: each vertex moved to where it is seen
#if MOVING
uniform vec3 u_body_velocity;  // u, c = 1
uniform vec3 u_body_origin;    // the body's origin at time 0, world
uniform vec3 u_body_present;   // where that origin is at the observer's time, from the eye
uniform float u_body_squeeze;  // 1 - 1 / gamma_u (0: not contracted)
uniform float u_body_delay;    // 1: seen at the retarded time; 0: where it is (method plain)
out float v_source;
#endif
out vec3 v_world;
out vec3 v_normal;
out vec4 v_tangent;
out vec2 v_uv0;
out vec2 v_uv1;
out vec4 v_color;
void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
#if MOVING
  {
    // Contracted along u about the body's origin; then the light-travel time tau from the
    // point's present place r (from the eye): tau^2 (1 - u^2) + 2 tau (r.u) - r^2 = 0, the
    // root that keeps its digits for either sign of r.u (physics/motion.h); the point is seen
    // where it was then. Shading uses the file's normals: the body's rest-frame shape, lit by
    // the lights where they are.
    float speed = length(u_body_velocity);
    vec3 off = world.xyz - u_body_origin;
    off -= u_body_squeeze * dot(off, u_body_velocity) / (speed * speed) * u_body_velocity;
    vec3 r = u_body_present + off;
    float ru = dot(r, u_body_velocity), r2 = dot(r, r);
    float k = (1.0 - speed) * (1.0 + speed);
    float s = sqrt(ru * ru + k * r2);
    float tau = r2 == 0.0 ? 0.0 : (ru > 0.0 ? r2 / (ru + s) : (s - ru) / k) * u_body_delay;
    vec3 seen = r - u_body_velocity * tau;
    world = vec4(u_eye + seen, 1.0);
    v_source = sqrt(k) / (1.0 + dot(u_body_velocity, seen) / max(length(seen), 1e-30));
  }
#endif
  v_world = world.xyz;
  v_normal = u_normal_matrix * a_normal;
  v_tangent = vec4(mat3(u_model) * a_tangent.xyz, a_tangent.w);
  v_uv0 = a_uv0;
  v_uv1 = a_uv1;
  v_color = a_color;
#if ABERRATE
  // The direction to the vertex moved to where the observer sees it; its distance (and so
  // the depth order along each ray) is kept. Shading stays with v_world.
  vec3 d = world.xyz - u_eye;
  float r = length(d);
  world = vec4(u_eye + r * aberrate(d / max(r, 1e-30), u_aberration_beta, 1.0), 1.0);
#endif
  gl_Position = u_view_proj * world;
}
)";

// Outputs the fragment shader does not read are dropped when the program links, so a variant
// interpolates only the varyings it uses.
const char* const kFragmentShader = R"(
in vec3 v_world;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv0;
in vec2 v_uv1;
in vec4 v_color;
#if MOVING
in float v_source;
#endif
out vec4 o_color;

uniform vec3 u_eye;
uniform vec4 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
uniform vec3 u_emissive;
uniform float u_normal_scale;
uniform float u_occlusion_strength;
uniform float u_alpha_cutoff;
uniform sampler2D u_tex0, u_tex1, u_tex2, u_tex3, u_tex4;
uniform mat3 u_tex_xform[5];
uniform vec3 u_light_pos[8];
uniform vec3 u_light_dir[8];
uniform vec3 u_light_color[8];  // colour * intensity
uniform float u_light_range[8];
uniform vec2 u_light_cone[8];   // cos(outer), cos(inner)
uniform vec3 u_ambient;

const float PI = 3.14159265358979;

struct Surface {
  vec3 n, v, f0, diffuse_color;
  float a2, nv;
};

// One light's reflected radiance: l the unit direction to the light, e its irradiance.
vec3 shade(Surface s, vec3 l, vec3 e) {
  float nl = dot(s.n, l);
  if (nl <= 0.0) return vec3(0.0);
  vec3 h = normalize(l + s.v);
  float nh = max(dot(s.n, h), 0.0), vh = max(dot(s.v, h), 0.0);
  float x = 1.0 - vh, x2 = x * x;  // Schlick's (1 - v.h)^5, without pow's exp2(log2)
  vec3 f = s.f0 + (1.0 - s.f0) * (x2 * x2 * x);
  float dd = nh * nh * (s.a2 - 1.0) + 1.0;
  float dist = s.a2 / (PI * dd * dd);
  float k = s.a2 / 2.0;
  float vis = 0.25 / ((nl * (1.0 - k) + k) * (s.nv * (1.0 - k) + k));
  vec3 brdf = (1.0 - f) * s.diffuse_color / PI + f * dist * vis;
  return brdf * e * nl;
}

vec3 directional_light(Surface s, int i) { return shade(s, -u_light_dir[i], u_light_color[i]); }

vec3 point_light(Surface s, int i, bool spot, bool ranged) {
  vec3 d = u_light_pos[i] - v_world;
  float dist2 = max(dot(d, d), 1e-8);
  vec3 l = d * inversesqrt(dist2);
  float attenuation = 1.0 / dist2;
  if (ranged) {
    float r = sqrt(dist2) / u_light_range[i];
    attenuation *= clamp(1.0 - r * r * r * r, 0.0, 1.0);
  }
  if (spot) attenuation *= smoothstep(u_light_cone[i].x, u_light_cone[i].y, dot(-l, u_light_dir[i]));
  return shade(s, l, u_light_color[i] * attenuation);
}

void main() {
  vec4 base = u_base_color;
#if HAS_COLORS
  base *= v_color;
#endif
#if TEX0
  base *= texture(u_tex0, TEX0_COORD);
#endif
#if ALPHA_MODE == 1
  if (base.a < u_alpha_cutoff) discard;
#endif
  float alpha = ALPHA_MODE == 2 ? base.a : 1.0;
  vec3 emissive = u_emissive;
#if TEX4
  emissive *= texture(u_tex4, TEX4_COORD).rgb;
#endif
#if UNLIT
  o_color = vec4(base.rgb + emissive, alpha);
#else
#if HAS_NORMALS
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
#else
  vec3 dpx = dFdx(v_world), dpy = dFdy(v_world);
  vec3 n = normalize(cross(dpx, dpy));
#endif
#if TEX2
  vec3 t, b;
#if HAS_TANGENTS
  t = normalize(v_tangent.xyz - n * dot(n, v_tangent.xyz));
  b = cross(n, t) * v_tangent.w;
#else  // cotangent frame from screen-space derivatives
#if HAS_NORMALS
  vec3 dpx = dFdx(v_world), dpy = dFdy(v_world);
#endif
  vec2 uv = TEX2_UV;
  vec2 duvx = dFdx(uv), duvy = dFdy(uv);
  vec3 r1 = cross(dpy, n), r2 = cross(n, dpx);
  t = r1 * duvx.x + r2 * duvy.x;
  b = r1 * duvx.y + r2 * duvy.y;
  float s = inversesqrt(max(max(dot(t, t), dot(b, b)), 1e-20));
  t *= s; b *= s;
#endif
  vec3 tn = texture(u_tex2, TEX2_COORD).xyz * 2.0 - 1.0;
  tn.xy *= u_normal_scale;
  n = normalize(mat3(t, b, n) * tn);
#endif
  float metallic = u_metallic, roughness = u_roughness;
#if TEX1
  vec4 mr = texture(u_tex1, TEX1_COORD);
  roughness *= mr.g;
  metallic *= mr.b;
#endif
  roughness = clamp(roughness, 0.03, 1.0);
  metallic = clamp(metallic, 0.0, 1.0);
#if TEX3
  float occlusion = mix(1.0, texture(u_tex3, TEX3_COORD).r, u_occlusion_strength);
#else
  float occlusion = 1.0;
#endif
  Surface sf;
  sf.n = n;
  sf.v = normalize(u_eye - v_world);
  sf.nv = max(dot(n, sf.v), 1e-4);
  sf.f0 = mix(vec3(0.04), base.rgb, metallic);
  sf.diffuse_color = base.rgb * (1.0 - metallic);
  sf.a2 = roughness * roughness * roughness * roughness;
  vec3 color = u_ambient * base.rgb * occlusion;
  LIGHTS
  o_color = vec4(color + emissive, alpha);
#endif
#if MOVING && ALPHA_MODE != 2
  o_color.a = v_source;  // read by the effects (sky_pass.cpp)
#endif
}
)";

}  // namespace

struct ScenePass::Locations {
  GLint model, normal_matrix, view_proj, eye, aberration_beta, base_color, metallic, roughness,
      emissive, normal_scale, occlusion_strength, alpha_cutoff, ambient;
  GLint tex[kTextureSlots], tex_xform[kTextureSlots];
  GLint light_pos, light_dir, light_color, light_range, light_cone;
  GLint body_velocity, body_origin, body_present, body_squeeze, body_delay;
};

struct ScenePass::Variant {
  gl::Program program;
  Locations loc{};
  std::uint64_t frame = 0;  // the last draw() that used it, whose per-frame uniforms it holds
};

struct ScenePass::Variants {
  std::unordered_map<std::uint64_t, Variant> programs;
  std::uint64_t frame = 0;   // draw() calls so far
  std::size_t compiled = 0;  // programs compiled so far, evicted ones included
};

namespace {

// Light types as the shader names them; kept in the variant key, 2 bits a light.
enum LightType : std::uint64_t { kDirectional = 0, kPoint = 1, kSpot = 2 };

bool is_identity(const scene::TextureTransform& t) {
  return t.offset == glm::vec2(0.0f) && t.rotation == 0.0f && t.scale == glm::vec2(1.0f);
}

// The variant key's bits (key_of in ScenePass::draw): what the #defines of the shaders say.
namespace key {
constexpr int kUnlit = 0, kAlpha = 1 /* 2 bits */, kNormals = 3, kTangents = 4, kColors = 5,
              kTex = 6 /* 5 bits */, kTexUv1 = 11 /* 5 bits */, kTexXform = 16 /* 5 bits */,
              kAberrate = 21, kLightCount = 22 /* 4 bits */, kLightTypes = 26 /* 2 bits each */,
              kLightRanged = 42 /* 1 bit each */, kMoving = 50;
}  // namespace key

std::string variant_defines(std::uint64_t k) {
  auto bit = [&](int b) { return static_cast<int>((k >> b) & 1u); };
  std::string d;
  auto def = [&](const std::string& name, const std::string& value) {
    d += "#define " + name + " " + value + "\n";
  };
  def("ABERRATE", std::to_string(bit(key::kAberrate)));
  def("MOVING", std::to_string(bit(key::kMoving)));
  def("UNLIT", std::to_string(bit(key::kUnlit)));
  def("ALPHA_MODE", std::to_string((k >> key::kAlpha) & 3u));
  def("HAS_NORMALS", std::to_string(bit(key::kNormals)));
  def("HAS_TANGENTS", std::to_string(bit(key::kTangents)));
  def("HAS_COLORS", std::to_string(bit(key::kColors)));
  for (int i = 0; i < kTextureSlots; ++i) {
    const std::string n = "TEX" + std::to_string(i);
    const std::string uv = bit(key::kTexUv1 + i) != 0 ? "v_uv1" : "v_uv0";
    def(n, std::to_string(bit(key::kTex + i)));
    def(n + "_UV", uv);
    def(n + "_COORD", bit(key::kTexXform + i) != 0
                          ? "(u_tex_xform[" + std::to_string(i) + "] * vec3(" + uv + ", 1.0)).xy"
                          : uv);
  }
  std::string lights;
  const int count = static_cast<int>((k >> key::kLightCount) & 15u);
  for (int i = 0; i < count; ++i) {
    const auto type = (k >> (key::kLightTypes + 2 * i)) & 3u;
    const std::string idx = std::to_string(i);
    const std::string spot = type == kSpot ? "true" : "false";
    const std::string ranged = bit(key::kLightRanged + i) != 0 ? "true" : "false";
    lights += type == kDirectional
                  ? "color += directional_light(sf, " + idx + "); "
                  : "color += point_light(sf, " + idx + ", " + spot + ", " + ranged + "); ";
  }
  def("LIGHTS", lights);
  return d;
}

}  // namespace

Result<ScenePass> ScenePass::create(const gl::Api& gl) {
  ScenePass pass;
  pass.variants_ = std::make_shared<Variants>();
  // The default material on a plain primitive with the default rig compiles here, so that a
  // shader that cannot compile is found when the renderer is made, not at a draw.
  const std::uint64_t k = (1ull << key::kNormals) | (2ull << key::kLightCount);
  if (auto v = pass.variant(gl, k); !v) return v.error();
  return pass;
}

Result<ScenePass::Variant*> ScenePass::variant(const gl::Api& gl, std::uint64_t k) const {
  if (auto it = variants_->programs.find(k); it != variants_->programs.end()) return &it->second;
  const std::string defines = variant_defines(k);
  const std::string vs = std::string(glsl::kVersion) + defines + glsl::kAberrate + kVertexShader;
  const std::string fs = std::string(glsl::kVersion) + defines + kFragmentShader;
  auto program = gl::make_program(gl, vs.c_str(), fs.c_str());
  if (!program) return program.error();
  Variant v;
  v.program = std::move(*program);
  const GLuint p = v.program.id();
  auto u = [&](const std::string& name) { return gl.GetUniformLocation(p, name.c_str()); };
  Locations& loc = v.loc;
  loc.model = u("u_model");
  loc.normal_matrix = u("u_normal_matrix");
  loc.view_proj = u("u_view_proj");
  loc.eye = u("u_eye");
  loc.aberration_beta = u("u_aberration_beta");
  loc.base_color = u("u_base_color");
  loc.metallic = u("u_metallic");
  loc.roughness = u("u_roughness");
  loc.emissive = u("u_emissive");
  loc.normal_scale = u("u_normal_scale");
  loc.occlusion_strength = u("u_occlusion_strength");
  loc.alpha_cutoff = u("u_alpha_cutoff");
  loc.ambient = u("u_ambient");
  for (int i = 0; i < kTextureSlots; ++i) {
    loc.tex[i] = u("u_tex" + std::to_string(i));
    loc.tex_xform[i] = u("u_tex_xform[" + std::to_string(i) + "]");
  }
  loc.light_pos = u("u_light_pos");
  loc.light_dir = u("u_light_dir");
  loc.light_color = u("u_light_color");
  loc.light_range = u("u_light_range");
  loc.light_cone = u("u_light_cone");
  loc.body_velocity = u("u_body_velocity");
  loc.body_origin = u("u_body_origin");
  loc.body_present = u("u_body_present");
  loc.body_squeeze = u("u_body_squeeze");
  loc.body_delay = u("u_body_delay");
  gl.UseProgram(p);
  for (int i = 0; i < kTextureSlots; ++i) gl.Uniform1i(loc.tex[i], i);
  gl.UseProgram(0);
  if (auto st = gl::check_errors(gl, "scene shader set-up"); !st) return st.error();
  // A hostile scene could ask for many variants: the cache is bounded, and the program used
  // least recently goes (it compiles again when next needed).
  auto& programs = variants_->programs;
  if (programs.size() >= kMaxVariants) {
    programs.erase(std::min_element(
        programs.begin(), programs.end(),
        [](const auto& a, const auto& b) { return a.second.frame < b.second.frame; }));
  }
  ++variants_->compiled;
  return &programs.emplace(k, std::move(v)).first->second;
}

std::size_t ScenePass::variant_count() const { return variants_ ? variants_->programs.size() : 0; }

std::size_t ScenePass::variants_compiled() const { return variants_ ? variants_->compiled : 0; }

scene::Bounds seen_bounds(const GpuScene& gpu, const SceneMotion& motion, const glm::dvec3& eye,
                          double* nearest) {
  const scene::Scene& s = *gpu.scene;
  scene::Bounds out = s.bounds;
  if (nearest != nullptr) *nearest = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < s.instances.size() && k < motion.instances.size(); ++k) {
    const BodyMotion& b = motion.instances[k];
    const scene::Instance& inst = s.instances[k];
    if (b.velocity == glm::dvec3(0.0) || inst.mesh < 0 ||
        static_cast<std::size_t>(inst.mesh) >= gpu.meshes.size()) {
      continue;
    }
    for (const GpuPrimitive& p : gpu.meshes[static_cast<std::size_t>(inst.mesh)].primitives) {
      // The primitive's box in the world at time 0, contracted about the body's origin (a
      // linear map: the box of the mapped corners holds the mapped box).
      physics::Box box{glm::dvec3(std::numeric_limits<double>::max()),
                       glm::dvec3(std::numeric_limits<double>::lowest())};
      for (int c = 0; c < 8; ++c) {
        const glm::vec3 local((c & 1) ? p.bounds_max.x : p.bounds_min.x,
                              (c & 2) ? p.bounds_max.y : p.bounds_min.y,
                              (c & 4) ? p.bounds_max.z : p.bounds_min.z);
        glm::dvec3 w(inst.world * glm::vec4(local, 1.0f));
        if (motion.retarded) w = b.origin + physics::contract(w - b.origin, b.velocity);
        box.min = glm::min(box.min, w);
        box.max = glm::max(box.max, w);
      }
      const physics::Box seen = motion.retarded
                                    ? physics::retarded_bounds(box, b.velocity, motion.time, eye)
                                    : physics::Box{box.min + b.velocity * motion.time,
                                                   box.max + b.velocity * motion.time};
      out.extend(glm::vec3(seen.min));
      out.extend(glm::vec3(seen.max));
      if (nearest != nullptr) {
        const glm::dvec3 gap = glm::max(glm::max(seen.min - eye, eye - seen.max), glm::dvec3(0.0));
        *nearest = std::min(*nearest, glm::length(gap));
      }
    }
  }
  return out;
}

glm::vec2 depth_range_for(const scene::Bounds& bounds, const glm::vec3& eye) {
  if (bounds.empty) return {0.01f, 100.0f};
  const float far = (glm::length(bounds.center() - eye) + bounds.radius()) * 1.01f + 1e-3f;
  return {std::max(far * 2.5e-4f, 1e-5f), far};
}

namespace {

glm::mat3 uv_matrix(const scene::TextureTransform& t) {
  // KHR_texture_transform: uv' = T * R * S * uv, rotation counter-clockwise in UV space.
  const float c = std::cos(t.rotation), s = std::sin(t.rotation);
  const glm::mat3 translation(1, 0, 0, 0, 1, 0, t.offset.x, t.offset.y, 1);
  const glm::mat3 rotation(c, -s, 0, s, c, 0, 0, 0, 1);
  const glm::mat3 scale(t.scale.x, 0, 0, 0, t.scale.y, 0, 0, 0, 1);
  return translation * rotation * scale;
}

struct LightBlock {
  int count = 0;
  int type[kMaxLights] = {};
  float pos[kMaxLights * 3] = {}, dir[kMaxLights * 3] = {}, color[kMaxLights * 3] = {};
  float range[kMaxLights] = {}, cone[kMaxLights * 2] = {};
  glm::vec3 ambient{0.0f};
};

LightBlock gather_lights(const scene::Scene& s) {
  LightBlock b;
  auto add = [&](int type, glm::vec3 pos, glm::vec3 dir, glm::vec3 color, float range, float outer,
                 float inner) {
    if (b.count >= kMaxLights) return;
    const int i = b.count++;
    b.type[i] = type;
    for (int k = 0; k < 3; ++k) {
      b.pos[i * 3 + k] = pos[k];
      b.dir[i * 3 + k] = dir[k];
      b.color[i * 3 + k] = color[k];
    }
    b.range[i] = range;
    b.cone[i * 2] = std::cos(outer);
    b.cone[i * 2 + 1] = std::cos(inner);
  };
  if (s.lights.empty()) {
    add(0, {}, glm::normalize(glm::vec3(-0.4f, -0.8f, -0.45f)),
        glm::vec3(DefaultRig::kKeyIntensity), 0, 0, 0);
    add(0, {}, glm::normalize(glm::vec3(0.6f, -0.3f, 0.75f)), glm::vec3(DefaultRig::kFillIntensity),
        0, 0, 0);
    b.ambient = glm::vec3(DefaultRig::kAmbient) + s.ambient;
    return b;
  }
  for (const auto& l : s.lights) {
    const int type = l.type == scene::Light::Type::directional ? 0
                     : l.type == scene::Light::Type::point     ? 1
                                                               : 2;
    add(type, l.position, glm::normalize(l.direction), l.color * l.intensity, l.range,
        l.outer_cone_angle, l.inner_cone_angle);
  }
  b.ambient = s.ambient;
  return b;
}

}  // namespace

namespace {

// Draws one primitive's vertices. A frame that can be stopped (FenceBudget::chunk) draws a
// primitive of independent triangles, lines or points in chunks, counting each and stopping
// between them; strips, fans and loops are drawn whole. The same primitives in the same order
// either way, so the same pixels.
Status submit(const gl::Api& gl, const GpuPrimitive& p, FenceBudget* budget) {
  const auto stopped = [] {
    return make_error(ErrorCode::deadline_exceeded,
                      "the render was stopped (its deadline passed or it was cancelled)");
  };
  if (budget != nullptr && budget->stopped()) return stopped();
  const long per_primitive = p.mode == GL_TRIANGLES ? 3
                             : p.mode == GL_LINES   ? 2
                             : p.mode == GL_POINTS  ? 1
                                                    : 0;
  const long chunk = budget != nullptr ? budget->chunk() * per_primitive : 0;
  const long count = p.count;
  const long step = chunk > 0 ? chunk : count;
  for (long first = 0; first < count; first += step) {
    const long n = std::min(step, count - first);
    if (p.indexed) {
      const auto offset = static_cast<std::uintptr_t>(first) * sizeof(std::uint32_t);
      gl.DrawElements(p.mode, static_cast<GLsizei>(n), GL_UNSIGNED_INT,
                      reinterpret_cast<const void*>(offset));
    } else {
      gl.DrawArrays(p.mode, static_cast<GLint>(first), static_cast<GLsizei>(n));
    }
    if (budget == nullptr) continue;
    budget->submitted(gl, chunk > 0 ? n / per_primitive : p.primitives);
    if (budget->stopped()) return stopped();
  }
  return {};
}

// One primitive of one instance to draw, with its material and distance from the eye.
struct DrawItem {
  const scene::Instance* instance;
  const GpuPrimitive* prim;
  const scene::Material* material;
  float distance;
  const BodyMotion* motion;  // null: at rest
};

// The motion of instance k, or null when it is at rest.
const BodyMotion* motion_of(const SceneCamera& camera, std::size_t k) {
  if (camera.motion == nullptr || k >= camera.motion->instances.size()) return nullptr;
  const BodyMotion& b = camera.motion->instances[k];
  return b.velocity == glm::dvec3(0.0) ? nullptr : &b;
}

// The items a camera sees: opaque and masked ones, and blended ones sorted back to front.
// With `cull`, primitives whose box lies outside the camera's frustum are left out (a face or
// atlas tile sees a sixth of the sky or less; llvmpipe would shade and bin all their
// vertices); not when vertices are aberrated (method polygon) or belong to a moving body: they
// move out of their boxes.
void collect_items(const GpuScene& gpu, const std::vector<GpuMesh>& meshes,
                   const SceneCamera& camera, bool cull, std::vector<DrawItem>& opaque,
                   std::vector<DrawItem>& blended) {
  static const scene::Material kDefaultMaterial{};
  const scene::Scene& s = *gpu.scene;
  const auto planes =
      physics::frustum_planes(glm::dmat4(camera.projection) * glm::dmat4(camera.view));
  for (std::size_t k = 0; k < s.instances.size(); ++k) {
    const scene::Instance& inst = s.instances[k];
    if (inst.mesh < 0 || static_cast<std::size_t>(inst.mesh) >= meshes.size()) continue;
    const BodyMotion* motion = motion_of(camera, k);
    const std::vector<GpuMesh>& source =
        motion != nullptr && camera.moving_meshes != nullptr ? *camera.moving_meshes : meshes;
    if (static_cast<std::size_t>(inst.mesh) >= source.size()) continue;
    for (const GpuPrimitive& p : source[static_cast<std::size_t>(inst.mesh)].primitives) {
      if (cull && motion == nullptr &&
          physics::box_outside_frustum(planes, glm::dmat4(inst.world), glm::dvec3(p.bounds_min),
                                       glm::dvec3(p.bounds_max))) {
        continue;
      }
      const scene::Material* m =
          (p.material >= 0 && static_cast<std::size_t>(p.material) < s.materials.size())
              ? &s.materials[static_cast<std::size_t>(p.material)]
              : &kDefaultMaterial;
      const float d = glm::length(glm::vec3(inst.world[3]) - camera.eye);
      (m->alpha_mode == scene::AlphaMode::blend ? blended : opaque)
          .push_back({&inst, &p, m, d, motion});
    }
  }
  std::stable_sort(blended.begin(), blended.end(),
                   [](const DrawItem& a, const DrawItem& b) { return a.distance > b.distance; });
}

const GpuTexture* texture_of(const GpuScene& gpu, const scene::TextureRef& ref) {
  if (ref.texture < 0 || static_cast<std::size_t>(ref.texture) >= gpu.textures.size())
    return nullptr;
  return &gpu.textures[static_cast<std::size_t>(ref.texture)];
}

std::array<const scene::TextureRef*, kTextureSlots> texture_slots(const scene::Material& m) {
  return {&m.base_color_texture, &m.metallic_roughness_texture, &m.normal_texture,
          &m.occlusion_texture, &m.emissive_texture};
}

// The key bits a draw sets for every lit item: the lights' count, types and ranges.
std::uint64_t lights_key_of(const LightBlock& lights) {
  std::uint64_t k = static_cast<std::uint64_t>(lights.count) << key::kLightCount;
  for (int i = 0; i < lights.count; ++i) {
    k |= static_cast<std::uint64_t>(lights.type[i]) << (key::kLightTypes + 2 * i);
    if (lights.range[i] > 0.0f) k |= 1ull << (key::kLightRanged + i);
  }
  return k;
}

// Which variant draws a primitive with a material: the features it uses and nothing else.
std::uint64_t variant_key(const GpuScene& gpu, const DrawItem& it, bool aberrate,
                          std::uint64_t lights_key) {
  const scene::Material& m = *it.material;
  std::uint64_t k = (aberrate ? 1ull << key::kAberrate : 0) | (m.unlit ? 1ull << key::kUnlit : 0) |
                    (static_cast<std::uint64_t>(m.alpha_mode == scene::AlphaMode::opaque ? 0
                                                : m.alpha_mode == scene::AlphaMode::mask ? 1
                                                                                         : 2)
                     << key::kAlpha) |
                    (it.prim->has_colors ? 1ull << key::kColors : 0) |
                    (it.motion != nullptr ? 1ull << key::kMoving : 0);
  const auto slots = texture_slots(m);
  for (int i = 0; i < kTextureSlots; ++i) {
    const bool lit_only = i == 1 || i == 2 || i == 3;  // unused by unlit materials
    if (texture_of(gpu, *slots[i]) == nullptr || (m.unlit && lit_only)) continue;
    k |= 1ull << (key::kTex + i);
    if (slots[i]->texcoord == 1) k |= 1ull << (key::kTexUv1 + i);
    if (!is_identity(slots[i]->transform)) k |= 1ull << (key::kTexXform + i);
  }
  if (!m.unlit) {
    k |= lights_key;
    if (it.prim->has_normals) k |= 1ull << key::kNormals;
    if (it.prim->has_tangents && (k & (1ull << (key::kTex + 2))) != 0) k |= 1ull << key::kTangents;
  }
  return k;
}

}  // namespace

// A moving body's uniforms; its present place from the eye in double, so that a large time
// does not cost the float positions their digits.
void ScenePass::set_body_uniforms(const gl::Api& gl, const Locations& L, const BodyMotion& b,
                                  const SceneCamera& camera) {
  const double speed = glm::length(b.velocity);
  const glm::dvec3 present = b.origin + b.velocity * camera.motion->time - glm::dvec3(camera.eye);
  gl.Uniform3f(L.body_velocity, static_cast<float>(b.velocity.x), static_cast<float>(b.velocity.y),
               static_cast<float>(b.velocity.z));
  gl.Uniform3f(L.body_origin, static_cast<float>(b.origin.x), static_cast<float>(b.origin.y),
               static_cast<float>(b.origin.z));
  gl.Uniform3f(L.body_present, static_cast<float>(present.x), static_cast<float>(present.y),
               static_cast<float>(present.z));
  const bool retarded = camera.motion->retarded;
  gl.Uniform1f(
      L.body_squeeze,
      retarded ? static_cast<float>(1.0 - std::sqrt((1.0 - speed) * (1.0 + speed))) : 0.0f);
  gl.Uniform1f(L.body_delay, retarded ? 1.0f : 0.0f);
}

Status ScenePass::draw(const gl::Api& gl, const GpuScene& gpu, const SceneCamera& camera,
                       const std::vector<GpuMesh>* meshes_override, FenceBudget* budget) const {
  const scene::Scene& s = *gpu.scene;
  const std::uint64_t frame = ++variants_->frame;
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.DepthMask(GL_TRUE);
  gl.Disable(GL_BLEND);
  if (camera.scissor.z > 0) {
    gl.Enable(GL_SCISSOR_TEST);
    gl.Scissor(camera.scissor.x, camera.scissor.y, camera.scissor.z, camera.scissor.w);
  } else {
    gl.Disable(GL_SCISSOR_TEST);
  }
  gl.FrontFace(GL_CCW);
  gl.CullFace(GL_BACK);
  gl.PointSize(3.0f);
  gl.LineWidth(1.0f);

  const glm::mat4 view_proj = camera.projection * camera.view;
  const LightBlock lights = gather_lights(s);
  const bool aberrate = camera.aberration_beta != glm::vec3(0.0f);
  const std::uint64_t lights_key = lights_key_of(lights);
  // The per-frame uniforms, once for each program this draw uses.
  auto set_frame_uniforms = [&](Variant& v) {
    if (v.frame == frame) return;
    v.frame = frame;
    const Locations& L = v.loc;
    gl.UniformMatrix4fv(L.view_proj, 1, GL_FALSE, glm::value_ptr(view_proj));
    gl.Uniform3fv(L.eye, 1, glm::value_ptr(camera.eye));
    gl.Uniform3fv(L.aberration_beta, 1, glm::value_ptr(camera.aberration_beta));
    if (lights.count > 0) {
      gl.Uniform3fv(L.light_pos, lights.count, lights.pos);
      gl.Uniform3fv(L.light_dir, lights.count, lights.dir);
      gl.Uniform3fv(L.light_color, lights.count, lights.color);
      gl.Uniform1fv(L.light_range, lights.count, lights.range);
      gl.Uniform2fv(L.light_cone, lights.count, lights.cone);
    }
    gl.Uniform3fv(L.ambient, 1, glm::value_ptr(lights.ambient));
  };

  // Opaque and masked first; blended instances afterwards, back to front.
  std::vector<DrawItem> opaque, blended;
  const std::vector<GpuMesh>& meshes = meshes_override != nullptr ? *meshes_override : gpu.meshes;
  collect_items(gpu, meshes, camera, !aberrate, opaque, blended);

  auto draw_items = [&](const std::vector<DrawItem>& items) -> Status {
    for (const DrawItem& it : items) {
      auto v = variant(gl, variant_key(gpu, it, aberrate, lights_key));
      if (!v) return v.error();
      Variant& var = **v;
      gl.UseProgram(var.program.id());
      set_frame_uniforms(var);
      const Locations& L = var.loc;
      const scene::Material& m = *it.material;
      const glm::mat4& model = it.instance->world;
      const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(model)));
      gl.UniformMatrix4fv(L.model, 1, GL_FALSE, glm::value_ptr(model));
      gl.UniformMatrix3fv(L.normal_matrix, 1, GL_FALSE, glm::value_ptr(normal_matrix));
      gl.Uniform4fv(L.base_color, 1, glm::value_ptr(m.base_color_factor));
      gl.Uniform1f(L.metallic, m.metallic_factor);
      gl.Uniform1f(L.roughness, m.roughness_factor);
      const glm::vec3 emissive = m.emissive_factor * m.emissive_strength;
      gl.Uniform3fv(L.emissive, 1, glm::value_ptr(emissive));
      gl.Uniform1f(L.normal_scale, m.normal_scale);
      gl.Uniform1f(L.occlusion_strength, m.occlusion_strength);
      gl.Uniform1f(L.alpha_cutoff, m.alpha_cutoff);
      if (it.motion != nullptr) set_body_uniforms(gl, L, *it.motion, camera);
      const auto slots = texture_slots(m);
      for (int i = 0; i < kTextureSlots; ++i) {
        const GpuTexture* t = texture_of(gpu, *slots[i]);
        if (t == nullptr) continue;  // the variant does not sample this slot
        gl.ActiveTexture(static_cast<GLenum>(GL_TEXTURE0 + i));
        const bool srgb = i == 0 || i == 4;  // base colour and emissive are sRGB-encoded
        gl.BindTexture(GL_TEXTURE_2D, srgb ? t->srgb.id() : t->linear.id());
        const glm::mat3 xf = uv_matrix(slots[i]->transform);
        gl.UniformMatrix3fv(L.tex_xform[i], 1, GL_FALSE, glm::value_ptr(xf));
      }
      // A mirroring world matrix flips the winding of front faces.
      const bool mirrored = glm::determinant(glm::mat3(model)) < 0.0f;
      gl.FrontFace(mirrored ? GL_CW : GL_CCW);
      if (m.double_sided)
        gl.Disable(GL_CULL_FACE);
      else
        gl.Enable(GL_CULL_FACE);
      gl.BindVertexArray(it.prim->vao.id());
      if (!it.prim->has_colors) gl.VertexAttrib4f(5, 1, 1, 1, 1);
      if (auto st = submit(gl, *it.prim, budget); !st) return st;
    }
    return {};
  };
  Status drawn = draw_items(opaque);
  if (drawn && !blended.empty()) {
    gl.Enable(GL_BLEND);
    gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl.DepthMask(GL_FALSE);
    drawn = draw_items(blended);
  }
  // Leaves the GL state as it found it whether the draw finished or not.
  gl.BindVertexArray(0);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.FrontFace(GL_CCW);
  gl.DepthMask(GL_TRUE);
  gl.Disable(GL_BLEND);
  gl.UseProgram(0);
  return drawn;
}

}  // namespace terrell::pipeline
