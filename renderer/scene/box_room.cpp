// Terrell built-in test scene: the box room (see box_room.h for the layout). Everything here is
// generated from integer pixel loops and exact axis-aligned geometry, so the output is the same
// bytes on every call.
#include "renderer/scene/box_room.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace terrell::scene {
namespace {

// GL enum values used by glTF samplers.
constexpr int kGlLinear = 0x2601;
constexpr int kGlLinearMipmapLinear = 0x2703;
constexpr int kGlRepeat = 0x2901;
constexpr int kGlClampToEdge = 0x812F;

// sRGB texel values (base colour textures are sRGB).
struct Rgb8 {
  int r, g, b;
};
constexpr Rgb8 kCheckerLight{240, 240, 240};
constexpr Rgb8 kCheckerDark{176, 176, 176};
constexpr Rgb8 kGridLine{28, 28, 28};
constexpr Rgb8 kMarking{16, 16, 16};

// The 1 m tile: kTilePixels texels per metre; grid lines kTileLine texels wide on each edge, so
// a repeated tile shows 2 * kTileLine texels (about 3 cm) of line centred on every metre.
constexpr int kTilePixels = 256;
constexpr int kTileLine = 4;

// The far-wall texture: 8 m x 4 m at kFarPixelsPerMetre, with the same grid, checker and line
// width as the tile, plus the cross and ring.
constexpr int kFarPixelsPerMetre = 128;
constexpr int kFarLine = 2;                 // texels on each side of a metre line
constexpr float kMarkingHalfWidth = 0.05f;  // metres: cross bars and ring are 10 cm wide
constexpr float kRingRadius = 1.5f;         // metres, centred on the wall's centre

void put_pixel(Image& image, int x, int y, Rgb8 c) {
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width) +
                         static_cast<std::size_t>(x)) *
                        4u;
  image.rgba8[i + 0] = static_cast<std::uint8_t>(c.r);
  image.rgba8[i + 1] = static_cast<std::uint8_t>(c.g);
  image.rgba8[i + 2] = static_cast<std::uint8_t>(c.b);
  image.rgba8[i + 3] = 255;
}

Rgb8 mix(Rgb8 a, Rgb8 b, float t) {
  auto lerp = [t](int u, int v) {
    return static_cast<int>(
        std::lround(static_cast<float>(u) + (static_cast<float>(v) - static_cast<float>(u)) * t));
  };
  return Rgb8{lerp(a.r, b.r), lerp(a.g, b.g), lerp(a.b, b.b)};
}

Image allocate_image(int width, int height, std::string name) {
  Image image;
  image.width = width;
  image.height = height;
  image.rgba8.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4u, 0);
  image.name = std::move(name);
  return image;
}

// Base pattern at texel (x, y) for a texture with `ppm` texels per metre and `line` texels of
// grid line on each side of every metre boundary: a 0.5 m two-tone checker under the grid.
Rgb8 grid_checker(int x, int y, int ppm, int line) {
  const int mx = x % ppm;
  const int my = y % ppm;
  if (mx < line || mx >= ppm - line || my < line || my >= ppm - line) return kGridLine;
  const int half = ppm / 2;
  return ((x / half + y / half) % 2 == 0) ? kCheckerLight : kCheckerDark;
}

// One metre of wall: checker plus grid lines, kTilePixels x kTilePixels, repeat wrap.
Image make_tile_image() {
  Image image = allocate_image(kTilePixels, kTilePixels, "box-room-tile");
  for (int y = 0; y < kTilePixels; ++y) {
    for (int x = 0; x < kTilePixels; ++x) {
      put_pixel(image, x, y, grid_checker(x, y, kTilePixels, kTileLine));
    }
  }
  return image;
}

// The far wall, 8 m x 4 m: the tile pattern plus a cross through the centre and a ring.
// Row 0 is the top of the wall (y = 4 m), column 0 its left edge (x = -4 m) seen from inside.
Image make_far_wall_image() {
  const float width_m = kBoxRoomMaxX - kBoxRoomMinX;
  const float height_m = kBoxRoomMaxY - kBoxRoomMinY;
  const int width = static_cast<int>(width_m) * kFarPixelsPerMetre;
  const int height = static_cast<int>(height_m) * kFarPixelsPerMetre;
  Image image = allocate_image(width, height, "box-room-far-wall");
  const float ppm = static_cast<float>(kFarPixelsPerMetre);
  const float cx = 0.5f * static_cast<float>(width);   // texels
  const float cy = 0.5f * static_cast<float>(height);  // texels
  const float half_width = kMarkingHalfWidth * ppm;    // texels
  const float ring_radius = kRingRadius * ppm;         // texels
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      Rgb8 c = grid_checker(x, y, kFarPixelsPerMetre, kFarLine);
      const float px = static_cast<float>(x) + 0.5f - cx;  // texel centre relative to the middle
      const float py = static_cast<float>(y) + 0.5f - cy;
      // Coverage of a band of half-width `half_width` at distance d, one texel of soft edge.
      auto coverage = [half_width](float d) {
        return std::clamp(half_width + 0.5f - std::fabs(d), 0.0f, 1.0f);
      };
      const float cross = std::max(coverage(px), coverage(py));
      const float ring = coverage(std::sqrt(px * px + py * py) - ring_radius);
      const float mark = std::max(cross, ring);
      if (mark > 0.0f) c = mix(c, kMarking, mark);
      put_pixel(image, x, y, c);
    }
  }
  return image;
}

// A rectangular face subdivided into nu x nv quads. `origin` is the top-left corner as seen
// from the front side (the side `normal` points to), `right` and `down` unit axes along it,
// `width` and `height` its extents along them (metres). Texture coordinates are (distance along
// right, distance along down) in metres, or normalised to [0, 1] when `normalized_uv`.
struct Face {
  glm::vec3 origin{0.0f};
  glm::vec3 right{1.0f, 0.0f, 0.0f};
  glm::vec3 down{0.0f, -1.0f, 0.0f};
  glm::vec3 normal{0.0f, 0.0f, 1.0f};
  float width = 1.0f;   // metres
  float height = 1.0f;  // metres
  int nu = 1;
  int nv = 1;
  bool normalized_uv = false;
};

// Axis-aligned face of a box with centre `center` and half extents `half` (metres), front side
// along `normal` (a unit axis vector). With `inward` the face lies on the side opposite to
// `normal` and faces into the box (room walls); otherwise on the `normal` side, facing out. Image
// "up" is +Y on vertical faces and -Z (towards the far wall) on floor, ceiling and box tops, so
// textures read upright from the front.
Face axis_face(const glm::vec3& center, const glm::vec3& half, const glm::vec3& normal, bool inward,
               float max_cell) {
  const bool horizontal = normal.y != 0.0f;
  const glm::vec3 up = horizontal ? glm::vec3(0.0f, 0.0f, -1.0f) : glm::vec3(0.0f, 1.0f, 0.0f);
  Face f;
  f.normal = normal;
  f.right = glm::cross(-normal, up);
  f.down = -up;
  f.width = 2.0f * glm::dot(glm::abs(f.right), half);
  f.height = 2.0f * glm::dot(glm::abs(f.down), half);
  const float depth = glm::dot(glm::abs(normal), half);
  const glm::vec3 face_center = inward ? center - normal * depth : center + normal * depth;
  f.origin = face_center - f.right * (0.5f * f.width) - f.down * (0.5f * f.height);
  f.nu = std::max(1, static_cast<int>(std::ceil(f.width / max_cell - 1e-4f)));
  f.nv = std::max(1, static_cast<int>(std::ceil(f.height / max_cell - 1e-4f)));
  return f;
}

// Appends the face's vertices and triangles to `p`, counter-clockwise seen from the front.
void append_face(Primitive& p, const Face& f) {
  const auto base = static_cast<std::uint32_t>(p.positions.size());
  const auto stride = static_cast<std::uint32_t>(f.nu + 1);
  for (int j = 0; j <= f.nv; ++j) {
    const float s = f.height * static_cast<float>(j) / static_cast<float>(f.nv);  // metres
    for (int i = 0; i <= f.nu; ++i) {
      const float t = f.width * static_cast<float>(i) / static_cast<float>(f.nu);  // metres
      p.positions.push_back(f.origin + f.right * t + f.down * s);
      p.normals.push_back(f.normal);
      p.texcoords0.push_back(f.normalized_uv ? glm::vec2(t / f.width, s / f.height)
                                             : glm::vec2(t, s));
    }
  }
  // Triangle (a, b, c) with b one step along right and c one step along down winds
  // counter-clockwise about right x down; flip it when that points away from the normal.
  const bool ccw = glm::dot(glm::cross(f.right, f.down), f.normal) > 0.0f;
  for (int j = 0; j < f.nv; ++j) {
    for (int i = 0; i < f.nu; ++i) {
      const std::uint32_t a =
          base + static_cast<std::uint32_t>(j) * stride + static_cast<std::uint32_t>(i);
      const std::uint32_t b = a + 1;
      const std::uint32_t c = a + stride;
      const std::uint32_t d = c + 1;
      if (ccw) {
        p.indices.insert(p.indices.end(), {a, b, c, b, d, c});
      } else {
        p.indices.insert(p.indices.end(), {a, c, b, b, c, d});
      }
    }
  }
}

Material make_material(std::string name, glm::vec3 tint, int texture, float roughness) {
  Material m;
  m.name = std::move(name);
  m.base_color_factor = glm::vec4(tint, 1.0f);
  m.base_color_texture.texture = texture;
  m.metallic_factor = 0.0f;
  m.roughness_factor = roughness;
  m.alpha_mode = AlphaMode::opaque;
  m.double_sided = false;
  return m;
}

int add_mesh(Scene& scene, std::string name, Primitive primitive) {
  Mesh mesh;
  mesh.name = std::move(name);
  mesh.primitives.push_back(std::move(primitive));
  scene.meshes.push_back(std::move(mesh));
  return static_cast<int>(scene.meshes.size()) - 1;
}

struct WallSpec {
  const char* name;
  glm::vec3 inward_normal;
  glm::vec3 tint;  // linear RGB
};

struct BoxSpec {
  const char* name;
  glm::vec3 base_center;  // centre of the bottom face, on the floor (y = 0), metres
  glm::vec3 size;         // full extents, metres
  glm::vec3 color;        // linear RGB
};

}  // namespace

Scene make_box_room() {
  Scene scene;
  scene.name = "box-room";

  // Images, samplers, textures.
  scene.images.push_back(make_tile_image());      // 0: 1 m tile
  scene.images.push_back(make_far_wall_image());  // 1: far wall with cross and ring
  Sampler repeat;                                 // 0: linear, mipmapped, repeat
  repeat.mag_filter = kGlLinear;
  repeat.min_filter = kGlLinearMipmapLinear;
  repeat.wrap_s = kGlRepeat;
  repeat.wrap_t = kGlRepeat;
  Sampler clamp = repeat;  // 1: as 0, clamp to edge
  clamp.wrap_s = kGlClampToEdge;
  clamp.wrap_t = kGlClampToEdge;
  scene.samplers = {repeat, clamp};
  scene.textures = {Texture{0, 0}, Texture{1, 1}};
  constexpr int kTileTexture = 0;
  constexpr int kFarTexture = 1;

  // Walls: one primitive each, 1 m cells, normals into the room.
  const glm::vec3 room_min(kBoxRoomMinX, kBoxRoomMinY, kBoxRoomMinZ);
  const glm::vec3 room_max(kBoxRoomMaxX, kBoxRoomMaxY, kBoxRoomMaxZ);
  const glm::vec3 room_center = 0.5f * (room_min + room_max);
  const glm::vec3 room_half = 0.5f * (room_max - room_min);
  constexpr float kWallCell = 1.0f;  // metres
  const WallSpec walls[] = {
      {"floor", {0.0f, 1.0f, 0.0f}, {0.60f, 0.55f, 0.45f}},
      {"ceiling", {0.0f, -1.0f, 0.0f}, {0.80f, 0.80f, 0.80f}},
      {"left", {1.0f, 0.0f, 0.0f}, {0.80f, 0.36f, 0.30f}},
      {"right", {-1.0f, 0.0f, 0.0f}, {0.32f, 0.45f, 0.85f}},
      {"near", {0.0f, 0.0f, -1.0f}, {0.38f, 0.75f, 0.42f}},
      {"far", {0.0f, 0.0f, 1.0f}, {0.92f, 0.90f, 0.68f}},
  };
  for (const WallSpec& w : walls) {
    const std::string name = std::string("wall-") + w.name;
    const bool is_far = name == "wall-far";
    scene.materials.push_back(
        make_material(name, w.tint, is_far ? kFarTexture : kTileTexture, 0.9f));
    Primitive p;
    p.material = static_cast<int>(scene.materials.size()) - 1;
    Face f = axis_face(room_center, room_half, w.inward_normal, /*inward=*/true, kWallCell);
    f.normalized_uv = is_far;
    append_face(p, f);
    add_mesh(scene, name, std::move(p));
  }

  // Boxes on the floor: outward normals, no bottom face (it would lie on the floor), 25 cm cells.
  constexpr float kBoxCell = 0.25f;  // metres
  const BoxSpec boxes[] = {
      {"box-red", {-2.0f, 0.0f, -6.0f}, {1.0f, 1.0f, 1.0f}, {0.80f, 0.08f, 0.06f}},
      {"box-blue", {2.5f, 0.0f, -10.0f}, {1.0f, 2.5f, 1.0f}, {0.08f, 0.18f, 0.80f}},
      {"box-green", {-1.0f, 0.0f, -14.0f}, {1.5f, 1.5f, 1.5f}, {0.10f, 0.65f, 0.15f}},
      {"box-magenta", {1.5f, 0.0f, -3.0f}, {2.0f, 0.5f, 0.8f}, {0.70f, 0.15f, 0.65f}},
      {"box-orange", {-2.5f, 0.0f, 3.0f}, {0.8f, 0.8f, 0.8f}, {0.95f, 0.45f, 0.08f}},
  };
  const glm::vec3 box_normals[] = {
      {1.0f, 0.0f, 0.0f}, {-1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f},
      {0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, -1.0f},
  };
  std::vector<glm::vec3> origins(scene.meshes.size(), room_center);  // the walls'
  for (const BoxSpec& b : boxes) {
    scene.materials.push_back(make_material(b.name, b.color, kTileTexture, 0.7f));
    Primitive p;
    p.material = static_cast<int>(scene.materials.size()) - 1;
    const glm::vec3 half = 0.5f * b.size;
    const glm::vec3 center = b.base_center + glm::vec3(0.0f, half.y, 0.0f);
    for (const glm::vec3& n : box_normals) {
      append_face(p, axis_face(center, half, n, /*inward=*/false, kBoxCell));
    }
    add_mesh(scene, b.name, std::move(p));
    origins.push_back(center);
  }

  // One identity instance per mesh, and a node for each, named like its mesh ("box-red"), its
  // origin the box's centre (a request's scene.motions can move it).
  for (std::size_t i = 0; i < scene.meshes.size(); ++i) {
    Instance inst;
    inst.mesh = static_cast<int>(i);
    inst.world = glm::mat4(1.0f);
    inst.node = static_cast<int>(i);
    scene.instances.push_back(inst);
    Node node;
    node.name = scene.meshes[i].name;
    node.in_scene = true;
    node.origin = origins[i];
    scene.nodes.push_back(node);
  }

  // Point lights just below the ceiling, white, 30 cd each, infinite range.
  for (const float z : {0.0f, -8.0f, -14.0f}) {
    Light light;
    light.type = Light::Type::point;
    light.color = glm::vec3(1.0f);
    light.intensity = 30.0f;  // candela
    light.range = 0.0f;
    light.position = glm::vec3(0.0f, 3.8f, z);
    scene.lights.push_back(light);
  }
  scene.ambient = glm::vec3(0.15f);
  scene.background = glm::vec3(0.0f);

  // The observer: camera-local -Z is the view direction, so identity looks at the far wall.
  Camera camera;
  camera.name = "observer";
  camera.perspective = true;
  camera.yfov = 1.5707964f;  // radians: 90 degrees
  camera.aspect_ratio = 0.0f;
  camera.znear = 0.05f;  // metres
  camera.zfar = 100.0f;  // metres
  camera.position = glm::vec3(kBoxRoomEyeX, kBoxRoomEyeY, kBoxRoomEyeZ);
  camera.orientation = glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
  camera.node = -1;
  scene.cameras.push_back(camera);

  // Bounds and stats as the loader computes them (scene.h); nodes: one per instance.
  scene.bounds = compute_bounds(scene);
  compute_stats(scene);
  scene.stats.nodes = scene.instances.size();
  scene.stats.bytes = 0;  // nothing was read
  return scene;
}

}  // namespace terrell::scene
