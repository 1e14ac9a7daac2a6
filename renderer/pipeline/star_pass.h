// Terrell pipeline: the star field background (scene.background = stars) drawn as points at
// infinity, one pixel each. A star's radiance is its flux over the solid angle of the pixel
// (or face texel) it lands in, so the same star carries the same flux whichever face
// resolution draws it; drawn straight into the observer's image (method polygon) its direction
// is aberrated and its pixel's solid angle taken back to the rest frame (times D^2), so that the
// effects (sky_pass.h) then treat it like any other rest-frame radiance.
#pragma once

#include <cstdint>
#include <memory>

#include <glm/glm.hpp>

#include "renderer/core/result.h"
#include "renderer/gl/objects.h"
#include "renderer/physics/star_field.h"

namespace terrell::pipeline {

struct StarPassParams {
  glm::mat4 view_proj{1.0f};       // world directions -> clip: rotation and a perspective
  glm::vec2 tan_half{1.0f, 1.0f};  // the perspective's tan of half the field of view, x and y
  glm::vec2 viewport{1.0f, 1.0f};  // pixels
  glm::vec3 beta{0.0f};            // 0 in the rest frame; the observer's velocity for polygon
  float brightness = 1.0f;         // scale on every star's flux
};

class StarPass {
 public:
  static Result<StarPass> create(const gl::Api& gl);
  // Uploads the field (replacing any earlier one) when count or seed differ from the last.
  void set_field(const gl::Api& gl, int count, std::uint64_t seed);
  // Additively draws the stars into the bound framebuffer; no depth test or writes.
  void draw(const gl::Api& gl, const StarPassParams& params) const;

 private:
  gl::Program program_;
  gl::VertexArray vao_;
  gl::Buffer buffer_;
  int count_ = -1;
  std::uint64_t seed_ = 0;
  struct Locations;
  std::shared_ptr<const Locations> loc_;
};

}  // namespace terrell::pipeline
