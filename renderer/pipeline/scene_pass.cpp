// Terrell pipeline: scene shading (see scene_pass.h).
#include "renderer/pipeline/scene_pass.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "renderer/physics/frustum.h"
#include "renderer/pipeline/glsl.h"

namespace terrell::pipeline {

namespace {

constexpr int kMaxLights = 8;
constexpr int kTextureSlots = 5;  // base colour, metallic-roughness, normal, occlusion, emissive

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
out vec3 v_world;
out vec3 v_normal;
out vec4 v_tangent;
out vec2 v_uv0;
out vec2 v_uv1;
out vec4 v_color;
void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
  v_world = world.xyz;
  v_normal = u_normal_matrix * a_normal;
  v_tangent = vec4(mat3(u_model) * a_tangent.xyz, a_tangent.w);
  v_uv0 = a_uv0;
  v_uv1 = a_uv1;
  v_color = a_color;
  if (dot(u_aberration_beta, u_aberration_beta) > 0.0) {
    // The direction to the vertex moved to where the observer sees it; its distance (and so
    // the depth order along each ray) is kept. Shading stays with v_world.
    vec3 d = world.xyz - u_eye;
    float r = length(d);
    world = vec4(u_eye + r * aberrate(d / max(r, 1e-30), u_aberration_beta, 1.0), 1.0);
  }
  gl_Position = u_view_proj * world;
}
)";

const char* const kFragmentShader = R"(
in vec3 v_world;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv0;
in vec2 v_uv1;
in vec4 v_color;
out vec4 o_color;

uniform vec3 u_eye;
uniform vec4 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
uniform vec3 u_emissive;
uniform float u_normal_scale;
uniform float u_occlusion_strength;
uniform int u_alpha_mode;  // 0 opaque, 1 mask, 2 blend
uniform float u_alpha_cutoff;
uniform bool u_unlit;
uniform bool u_has_normals;
uniform bool u_has_tangents;
uniform bool u_has_colors;
uniform sampler2D u_tex0, u_tex1, u_tex2, u_tex3, u_tex4;
uniform bool u_tex_on[5];
uniform int u_tex_set[5];
uniform mat3 u_tex_xform[5];
uniform int u_light_count;
uniform int u_light_type[8];  // 0 directional, 1 point, 2 spot
uniform vec3 u_light_pos[8];
uniform vec3 u_light_dir[8];
uniform vec3 u_light_color[8];  // colour * intensity
uniform float u_light_range[8];
uniform vec2 u_light_cone[8];   // cos(outer), cos(inner)
uniform vec3 u_ambient;

const float PI = 3.14159265358979;

vec4 tex(sampler2D s, int i) {
  vec2 uv = u_tex_set[i] == 1 ? v_uv1 : v_uv0;
  return texture(s, (u_tex_xform[i] * vec3(uv, 1.0)).xy);
}

void main() {
  vec4 base = u_base_color;
  if (u_has_colors) base *= v_color;
  if (u_tex_on[0]) base *= tex(u_tex0, 0);
  if (u_alpha_mode == 1 && base.a < u_alpha_cutoff) discard;
  float alpha = u_alpha_mode == 2 ? base.a : 1.0;
  vec3 emissive = u_emissive;
  if (u_tex_on[4]) emissive *= tex(u_tex4, 4).rgb;
  if (u_unlit) { o_color = vec4(base.rgb + emissive, alpha); return; }

  vec3 dpx = dFdx(v_world), dpy = dFdy(v_world);
  vec3 n = u_has_normals ? normalize(v_normal) : normalize(cross(dpx, dpy));
  if (!gl_FrontFacing && u_has_normals) n = -n;
  if (u_tex_on[2]) {
    vec3 t, b;
    if (u_has_tangents) {
      t = normalize(v_tangent.xyz - n * dot(n, v_tangent.xyz));
      b = cross(n, t) * v_tangent.w;
    } else {  // cotangent frame from screen-space derivatives
      vec2 uv = u_tex_set[2] == 1 ? v_uv1 : v_uv0;
      vec2 duvx = dFdx(uv), duvy = dFdy(uv);
      vec3 r1 = cross(dpy, n), r2 = cross(n, dpx);
      t = r1 * duvx.x + r2 * duvy.x;
      b = r1 * duvx.y + r2 * duvy.y;
      float s = inversesqrt(max(max(dot(t, t), dot(b, b)), 1e-20));
      t *= s; b *= s;
    }
    vec3 tn = tex(u_tex2, 2).xyz * 2.0 - 1.0;
    tn.xy *= u_normal_scale;
    n = normalize(mat3(t, b, n) * tn);
  }
  float metallic = u_metallic, roughness = u_roughness;
  if (u_tex_on[1]) { vec4 mr = tex(u_tex1, 1); roughness *= mr.g; metallic *= mr.b; }
  roughness = clamp(roughness, 0.03, 1.0);
  metallic = clamp(metallic, 0.0, 1.0);
  float occlusion = u_tex_on[3] ? mix(1.0, tex(u_tex3, 3).r, u_occlusion_strength) : 1.0;

  vec3 v = normalize(u_eye - v_world);
  float nv = max(dot(n, v), 1e-4);
  vec3 f0 = mix(vec3(0.04), base.rgb, metallic);
  vec3 diffuse_color = base.rgb * (1.0 - metallic);
  float a2 = roughness * roughness * roughness * roughness;
  vec3 color = u_ambient * base.rgb * occlusion;
  for (int i = 0; i < u_light_count; ++i) {
    vec3 l;
    float attenuation = 1.0;
    if (u_light_type[i] == 0) {
      l = -u_light_dir[i];
    } else {
      vec3 d = u_light_pos[i] - v_world;
      float dist2 = max(dot(d, d), 1e-8);
      l = d * inversesqrt(dist2);
      attenuation = 1.0 / dist2;
      if (u_light_range[i] > 0.0) {
        float r = sqrt(dist2) / u_light_range[i];
        attenuation *= clamp(1.0 - r * r * r * r, 0.0, 1.0);
      }
      if (u_light_type[i] == 2) {
        float cd = dot(-l, u_light_dir[i]);
        attenuation *= smoothstep(u_light_cone[i].x, u_light_cone[i].y, cd);
      }
    }
    float nl = dot(n, l);
    if (nl <= 0.0) continue;
    vec3 h = normalize(l + v);
    float nh = max(dot(n, h), 0.0), vh = max(dot(v, h), 0.0);
    vec3 f = f0 + (1.0 - f0) * pow(1.0 - vh, 5.0);
    float dd = nh * nh * (a2 - 1.0) + 1.0;
    float dist = a2 / (PI * dd * dd);
    float k = a2 / 2.0;
    float vis = 0.25 / ((nl * (1.0 - k) + k) * (nv * (1.0 - k) + k));
    vec3 brdf = (1.0 - f) * diffuse_color / PI + f * dist * vis;
    color += brdf * u_light_color[i] * attenuation * nl;
  }
  o_color = vec4(color + emissive, alpha);
}
)";

}  // namespace

struct ScenePass::Locations {
  GLint model, normal_matrix, view_proj, eye, aberration_beta, base_color, metallic, roughness,
      emissive, normal_scale, occlusion_strength, alpha_mode, alpha_cutoff, unlit, has_normals,
      has_tangents, has_colors, light_count, ambient;
  GLint tex[kTextureSlots], tex_on[kTextureSlots], tex_set[kTextureSlots], tex_xform[kTextureSlots];
  GLint light_type, light_pos, light_dir, light_color, light_range, light_cone;
};

Result<ScenePass> ScenePass::create(const gl::Api& gl) {
  const std::string vs = std::string(glsl::kVersion) + glsl::kAberrate + kVertexShader;
  const std::string fs = std::string(glsl::kVersion) + kFragmentShader;
  auto program = gl::make_program(gl, vs.c_str(), fs.c_str());
  if (!program) return program.error();
  ScenePass pass;
  pass.program_ = std::move(*program);
  auto loc = std::make_shared<Locations>();
  const GLuint p = pass.program_.id();
  auto u = [&](const std::string& name) { return gl.GetUniformLocation(p, name.c_str()); };
  loc->model = u("u_model");
  loc->normal_matrix = u("u_normal_matrix");
  loc->view_proj = u("u_view_proj");
  loc->eye = u("u_eye");
  loc->aberration_beta = u("u_aberration_beta");
  loc->base_color = u("u_base_color");
  loc->metallic = u("u_metallic");
  loc->roughness = u("u_roughness");
  loc->emissive = u("u_emissive");
  loc->normal_scale = u("u_normal_scale");
  loc->occlusion_strength = u("u_occlusion_strength");
  loc->alpha_mode = u("u_alpha_mode");
  loc->alpha_cutoff = u("u_alpha_cutoff");
  loc->unlit = u("u_unlit");
  loc->has_normals = u("u_has_normals");
  loc->has_tangents = u("u_has_tangents");
  loc->has_colors = u("u_has_colors");
  loc->light_count = u("u_light_count");
  loc->ambient = u("u_ambient");
  for (int i = 0; i < kTextureSlots; ++i) {
    const std::string k = "[" + std::to_string(i) + "]";
    loc->tex[i] = u("u_tex" + std::to_string(i));
    loc->tex_on[i] = u("u_tex_on" + k);
    loc->tex_set[i] = u("u_tex_set" + k);
    loc->tex_xform[i] = u("u_tex_xform" + k);
  }
  loc->light_type = u("u_light_type");
  loc->light_pos = u("u_light_pos");
  loc->light_dir = u("u_light_dir");
  loc->light_color = u("u_light_color");
  loc->light_range = u("u_light_range");
  loc->light_cone = u("u_light_cone");
  pass.loc_ = std::move(loc);
  gl.UseProgram(p);
  for (int i = 0; i < kTextureSlots; ++i) gl.Uniform1i(pass.loc_->tex[i], i);
  gl.UseProgram(0);
  if (auto st = gl::check_errors(gl, "scene shader set-up"); !st) return st.error();
  return pass;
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

void ScenePass::draw(const gl::Api& gl, const GpuScene& gpu, const SceneCamera& camera,
                     const std::vector<GpuMesh>* meshes_override) const {
  const scene::Scene& s = *gpu.scene;
  const Locations& L = *loc_;
  gl.UseProgram(program_.id());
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
  gl.UniformMatrix4fv(L.view_proj, 1, GL_FALSE, glm::value_ptr(view_proj));
  gl.Uniform3fv(L.eye, 1, glm::value_ptr(camera.eye));
  gl.Uniform3fv(L.aberration_beta, 1, glm::value_ptr(camera.aberration_beta));

  const LightBlock lights = gather_lights(s);
  gl.Uniform1i(L.light_count, lights.count);
  if (lights.count > 0) {
    gl.Uniform1iv(L.light_type, lights.count, lights.type);
    gl.Uniform3fv(L.light_pos, lights.count, lights.pos);
    gl.Uniform3fv(L.light_dir, lights.count, lights.dir);
    gl.Uniform3fv(L.light_color, lights.count, lights.color);
    gl.Uniform1fv(L.light_range, lights.count, lights.range);
    gl.Uniform2fv(L.light_cone, lights.count, lights.cone);
  }
  gl.Uniform3fv(L.ambient, 1, glm::value_ptr(lights.ambient));

  // Opaque and masked first; blended instances afterwards, back to front.
  struct Item {
    const scene::Instance* instance;
    const GpuPrimitive* prim;
    const scene::Material* material;
    float distance;
  };
  static const scene::Material kDefaultMaterial{};
  std::vector<Item> opaque, blended;
  const std::vector<GpuMesh>& meshes = meshes_override != nullptr ? *meshes_override : gpu.meshes;
  // Primitives whose box lies outside the camera's frustum are not drawn (a face or atlas tile
  // sees a sixth of the sky or less; llvmpipe would shade and bin all their vertices). Not when
  // vertices are aberrated (method polygon): they move out of their boxes.
  const bool cull = camera.aberration_beta == glm::vec3(0.0f);
  const auto planes =
      physics::frustum_planes(glm::dmat4(camera.projection) * glm::dmat4(camera.view));
  for (const scene::Instance& inst : s.instances) {
    if (inst.mesh < 0 || static_cast<std::size_t>(inst.mesh) >= meshes.size()) continue;
    for (const GpuPrimitive& p : meshes[static_cast<std::size_t>(inst.mesh)].primitives) {
      if (cull &&
          physics::box_outside_frustum(planes, glm::dmat4(inst.world), glm::dvec3(p.bounds_min),
                                       glm::dvec3(p.bounds_max))) {
        continue;
      }
      const scene::Material* m =
          (p.material >= 0 && static_cast<std::size_t>(p.material) < s.materials.size())
              ? &s.materials[static_cast<std::size_t>(p.material)]
              : &kDefaultMaterial;
      const float d = glm::length(glm::vec3(inst.world[3]) - camera.eye);
      (m->alpha_mode == scene::AlphaMode::blend ? blended : opaque).push_back({&inst, &p, m, d});
    }
  }
  std::stable_sort(blended.begin(), blended.end(),
                   [](const Item& a, const Item& b) { return a.distance > b.distance; });

  auto bind_texture = [&](int slot, const scene::TextureRef& ref, bool srgb) {
    gl.ActiveTexture(static_cast<GLenum>(GL_TEXTURE0 + slot));
    GLuint id = 0;
    if (ref.texture >= 0 && static_cast<std::size_t>(ref.texture) < gpu.textures.size()) {
      const GpuTexture& t = gpu.textures[static_cast<std::size_t>(ref.texture)];
      id = srgb ? t.srgb.id() : t.linear.id();
    }
    gl.Uniform1i(L.tex_on[slot], id != 0 ? 1 : 0);
    gl.BindTexture(GL_TEXTURE_2D, id != 0 ? id : gpu.white.id());
    if (id != 0) {
      gl.Uniform1i(L.tex_set[slot], ref.texcoord);
      const glm::mat3 xf = uv_matrix(ref.transform);
      gl.UniformMatrix3fv(L.tex_xform[slot], 1, GL_FALSE, glm::value_ptr(xf));
    }
  };

  auto draw_items = [&](const std::vector<Item>& items) {
    for (const Item& it : items) {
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
      gl.Uniform1i(L.alpha_mode, m.alpha_mode == scene::AlphaMode::opaque ? 0
                                 : m.alpha_mode == scene::AlphaMode::mask ? 1
                                                                          : 2);
      gl.Uniform1f(L.alpha_cutoff, m.alpha_cutoff);
      gl.Uniform1i(L.unlit, m.unlit ? 1 : 0);
      gl.Uniform1i(L.has_normals, it.prim->has_normals ? 1 : 0);
      gl.Uniform1i(L.has_tangents, it.prim->has_tangents ? 1 : 0);
      gl.Uniform1i(L.has_colors, it.prim->has_colors ? 1 : 0);
      bind_texture(0, m.base_color_texture, true);
      bind_texture(1, m.metallic_roughness_texture, false);
      bind_texture(2, m.normal_texture, false);
      bind_texture(3, m.occlusion_texture, false);
      bind_texture(4, m.emissive_texture, true);
      // A mirroring world matrix flips the winding of front faces.
      const bool mirrored = glm::determinant(glm::mat3(model)) < 0.0f;
      gl.FrontFace(mirrored ? GL_CW : GL_CCW);
      if (m.double_sided)
        gl.Disable(GL_CULL_FACE);
      else
        gl.Enable(GL_CULL_FACE);
      gl.BindVertexArray(it.prim->vao.id());
      if (!it.prim->has_colors) gl.VertexAttrib4f(5, 1, 1, 1, 1);
      if (it.prim->indexed) {
        gl.DrawElements(it.prim->mode, it.prim->count, GL_UNSIGNED_INT, nullptr);
      } else {
        gl.DrawArrays(it.prim->mode, 0, it.prim->count);
      }
    }
  };
  draw_items(opaque);
  if (!blended.empty()) {
    gl.Enable(GL_BLEND);
    gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl.DepthMask(GL_FALSE);
    draw_items(blended);
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_BLEND);
  }
  gl.BindVertexArray(0);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.FrontFace(GL_CCW);
  gl.UseProgram(0);
}

}  // namespace terrell::pipeline
