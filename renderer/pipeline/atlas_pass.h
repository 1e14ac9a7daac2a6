// Terrell pipeline: the face atlas looked up per output pixel. For each pixel of a perspective
// camera it takes the seen direction, maps it exactly to the rest frame (T_mapping^-1, the
// aberration of glsl.h), finds the rest-frame face, the atlas tile holding that direction and
// the tile's place in the atlas texture (a table texture with a texel per probe cell, so that
// uniform and adaptive tiles are found alike), and samples the atlas there (bilinear, no
// mipmaps, as the sphere's triangles do). The sphere's triangles give the same picture up to
// their interpolation error (physics::measure_interpolation_error, a quarter pixel at the
// adaptive tessellation), at the cost of ~10^5 small triangles that llvmpipe sets up one by
// one; this pass has no triangles and no interpolation error. With the plan's scene cap
// (physics::FaceAtlas::scene_cap), a pixel whose rest direction lies outside it shows the
// background without reading the atlas's tiles (the plan may have dropped them).
#pragma once

#include <array>
#include <memory>
#include <optional>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "renderer/core/result.h"
#include "renderer/gl/objects.h"
#include "renderer/physics/direction_cap.h"
#include "renderer/physics/face_atlas.h"

namespace terrell::pipeline {

struct AtlasLookupParams {
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // camera-local -> world, as seen by the observer
  double fov_y = 1.5707963267948966;           // radians
  int width = 0, height = 0;                   // the viewport, pixels
  glm::dvec3 beta{0.0};                        // the observer's velocity (world axes, c = 1)
  GLuint atlas = 0;                            // the atlas texture
  glm::vec4 uncovered{0.0f};                   // for a pixel whose tile is not in the plan
  // physics::FaceAtlas::scene_cap: a pixel whose rest direction lies outside it shows
  // `background` (linear RGBA), whether or not its tile is in the plan.
  std::optional<physics::DirectionCap> scene_cap;
  glm::vec4 background{0.0f};
  // Average four taps over each pixel's footprint where the atlas holds more texels than the
  // pixel spans (the sky cache's tiles, sized for a tile's most magnified point or kept from a
  // frame that needed more); off: one bilinear tap, the fresh atlas's (its goldens').
  bool footprint_filter = false;
};

class AtlasLookupPass {
 public:
  static Result<AtlasLookupPass> create(const gl::Api& gl);

  // The plan's tiles, for an atlas texture of atlas_width x atlas_height texels: uploads the
  // table (face, probe cell) -> its tile's physics::atlas_uv_transform (uniform and adaptive
  // plans alike). Call when the plan or texture changes.
  void set_tiles(const gl::Api& gl, const physics::FaceAtlas& atlas, int atlas_width,
                 int atlas_height);

  // Fills the bound framebuffer's viewport. Sets the GL state it needs (no depth, no blending).
  void draw(const gl::Api& gl, const AtlasLookupParams& params) const;

 private:
  static constexpr std::size_t kVariants = 4;  // scene-cap test (bit 0), footprint filter (bit 1)
  std::array<gl::Program, kVariants> programs_;
  gl::VertexArray vao_;
  gl::Texture table_;
  struct Locations;
  std::shared_ptr<const std::array<Locations, kVariants>> loc_;
};

}  // namespace terrell::pipeline
