// Terrell scene: a glTF 2.0 scene flattened to plain data, ready for upload.
// No GL, no tinygltf in this header. Units: metres; world space = glTF scene space
// (right-handed, +Y up). Objects are at rest in the scene frame S_obj unless a node moves
// (Node::velocity, the TERRELL_motion extension): then its pose is where it is at time 0.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace terrell::scene {

// glTF primitive modes; the values equal the GL enums (GL_POINTS ... GL_TRIANGLE_FAN).
enum class PrimitiveMode : int {
  points = 0,
  lines = 1,
  line_loop = 2,
  line_strip = 3,
  triangles = 4,
  triangle_strip = 5,
  triangle_fan = 6,
};

enum class AlphaMode { opaque, mask, blend };

// Decoded image, always 8-bit RGBA, rows top to bottom as in the file (glTF UV origin is the
// top-left corner, so v = 0 is row 0).
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba8;  // width * height * 4 bytes
  std::string name;
};

// Sampler state as GL enum values (glTF uses the GL numbers). min_filter may be a mipmap filter.
struct Sampler {
  int mag_filter = 0x2601;  // GL_LINEAR
  int min_filter = 0x2703;  // GL_LINEAR_MIPMAP_LINEAR
  int wrap_s = 0x2901;      // GL_REPEAT
  int wrap_t = 0x2901;      // GL_REPEAT
};

struct Texture {
  int image = -1;    // index into Scene::images (-1: texture unusable, treat as absent)
  int sampler = -1;  // index into Scene::samplers, -1 = default sampler
};

// KHR_texture_transform, applied as uv' = T * R * S * uv (see the extension spec).
struct TextureTransform {
  glm::vec2 offset{0.0f};
  float rotation = 0.0f;  // radians
  glm::vec2 scale{1.0f};
};

// A material's reference to a texture.
struct TextureRef {
  int texture = -1;  // index into Scene::textures; -1 = none
  int texcoord = 0;  // which TEXCOORD_n set (0 or 1); texCoord override from the transform applied
  TextureTransform transform;
  bool valid() const { return texture >= 0; }
};

// PBR metallic-roughness (glTF core), plus KHR_materials_unlit.
// Colour spaces: base colour and emissive textures are sRGB, all others linear.
struct Material {
  std::string name;
  glm::vec4 base_color_factor{1.0f};  // linear RGBA
  TextureRef base_color_texture;
  float metallic_factor = 1.0f;
  float roughness_factor = 1.0f;
  TextureRef metallic_roughness_texture;  // B = metallic, G = roughness
  TextureRef normal_texture;
  float normal_scale = 1.0f;
  TextureRef occlusion_texture;  // R = occlusion
  float occlusion_strength = 1.0f;
  glm::vec3 emissive_factor{0.0f};  // linear RGB
  TextureRef emissive_texture;
  float emissive_strength = 1.0f;  // KHR_materials_emissive_strength (1 when absent)
  AlphaMode alpha_mode = AlphaMode::opaque;
  float alpha_cutoff = 0.5f;
  bool double_sided = false;
  bool unlit = false;  // KHR_materials_unlit
};

// One drawable primitive with de-interleaved, fully decoded attributes (sparse accessors
// applied, normalized integers converted to float). All vectors other than positions are
// either empty or have positions.size() entries.
struct Primitive {
  PrimitiveMode mode = PrimitiveMode::triangles;
  std::vector<glm::vec3> positions;  // object space, metres
  std::vector<glm::vec3> normals;    // object space, unit (empty: flat normals are derived)
  std::vector<glm::vec4> tangents;   // xyz unit, w = handedness (empty: derived in the shader)
  std::vector<glm::vec2> texcoords0;
  std::vector<glm::vec2> texcoords1;
  std::vector<glm::vec4> colors0;      // linear RGBA (RGB accessors get alpha 1)
  std::vector<std::uint32_t> indices;  // empty = non-indexed draw; every index < positions.size()
  int material = -1;                   // index into Scene::materials, -1 = glTF default material
};

struct Mesh {
  std::string name;
  std::vector<Primitive> primitives;
};

// A mesh placed in the world: one per node that references a mesh, in scene-graph order.
struct Instance {
  int mesh = -1;          // index into Scene::meshes
  glm::mat4 world{1.0f};  // object -> world
  int node = -1;          // glTF node index it came from
};

// KHR_lights_punctual, resolved to world space.
struct Light {
  enum class Type { directional, point, spot };
  Type type = Type::point;
  glm::vec3 color{1.0f};                   // linear RGB
  float intensity = 1.0f;                  // lux (directional) or candela (point, spot)
  float range = 0.0f;                      // metres; 0 = infinite
  float inner_cone_angle = 0.0f;           // radians
  float outer_cone_angle = 0.7853982f;     // radians (pi/4)
  glm::vec3 position{0.0f};                // world space
  glm::vec3 direction{0.0f, 0.0f, -1.0f};  // world space, unit: the way the light points
};

// A camera on a node, resolved to world space.
struct Camera {
  std::string name;
  bool perspective = true;
  float yfov = 0.8f;          // radians (perspective)
  float aspect_ratio = 0.0f;  // 0 = not given
  float znear = 0.01f;
  float zfar = 0.0f;                  // 0 = infinite
  float xmag = 1.0f, ymag = 1.0f;     // orthographic half-extents
  glm::vec3 position{0.0f};           // world space
  glm::vec4 orientation{0, 0, 0, 1};  // unit quaternion [x, y, z, w], camera-local -> world
  int node = -1;
};

// A glTF node of the file (every node, in file order): what a request's scene.motions names.
struct Node {
  std::string name;
  int parent = -1;           // index into Scene::nodes; -1: a root
  bool in_scene = false;     // reached from the chosen scene's roots
  glm::vec3 origin{0.0f};    // world position of its origin at time 0 (when in_scene)
  glm::dvec3 velocity{0.0};  // TERRELL_motion: moves with this velocity (c = 1), children with it
};

struct Bounds {
  glm::vec3 min{0.0f};
  glm::vec3 max{0.0f};
  bool empty = true;
  glm::vec3 center() const { return 0.5f * (min + max); }
  float radius() const { return 0.5f * glm::length(max - min); }
  void extend(const glm::vec3& p) {
    if (empty) {
      min = max = p;
      empty = false;
      return;
    }
    min = glm::min(min, p);
    max = glm::max(max, p);
  }
};

struct SceneStats {
  std::size_t nodes = 0;
  std::size_t meshes = 0;
  std::size_t primitives = 0;
  std::size_t vertices = 0;
  std::size_t triangles = 0;  // triangles drawn over all instances
  std::size_t materials = 0;
  std::size_t textures = 0;
  std::size_t bytes = 0;  // input bytes
};

struct Scene {
  std::string name;
  std::vector<Image> images;
  std::vector<Sampler> samplers;
  std::vector<Texture> textures;
  std::vector<Material> materials;
  std::vector<Mesh> meshes;
  std::vector<Instance> instances;
  std::vector<Light> lights;    // empty: the renderer uses its documented default rig
  std::vector<Camera> cameras;  // in node order of the chosen scene
  std::vector<Node> nodes;      // every node of the file, in file order
  glm::vec3 background{0.0f};   // linear RGB of the sky where nothing is drawn
  glm::vec3 ambient{0.0f};      // linear RGB irradiance added everywhere (default rig sets it)
  Bounds bounds;                // world-space bounds of all instances
  SceneStats stats;
  std::vector<std::string> warnings;  // non-fatal problems found while loading
};

// World-space bounds over every instance's positions.
Bounds compute_bounds(const Scene& scene);
// Fills stats.{meshes,primitives,vertices,triangles,materials,textures} from the data.
void compute_stats(Scene& scene);

}  // namespace terrell::scene
