// Terrell pipeline: the sky pass, one full-screen shader that turns every output pixel into a
// viewing direction and looks the sky up there. It serves five jobs with one program:
//   - method `exact`: pixel -> observed direction -> rest-frame direction (the inverse
//     aberration map, exactly, per pixel) -> the rest-frame cube map (mipmapped);
//   - panoramas (`equirect`, `fisheye`): resampling an observer-frame cube map (no aberration
//     left to apply);
//   - the effects and tone mapping of any method: the observer image is the source, sampled
//     at the same pixel, and the pixel's direction gives its Doppler factor D;
//   - an equirectangular environment image as the background, drawn into the rest-frame faces
//     (no aberration) or under the `polygon` method's scene (with aberration).
// Effects (docs/physics.md): searchlight scales radiance by D^4; Doppler applies the colour
// model's 3x3 matrix for D (physics/doppler_color.h), tabulated over log D in a 1-D texture.
#pragma once

#include <memory>
#include <string>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "renderer/core/result.h"
#include "renderer/gl/objects.h"
#include "renderer/physics/projection.h"
#include "renderer/pipeline/frame.h"

namespace terrell::pipeline {

enum class SkySource {
  cube,      // a cube map sampled along the (rest-frame) direction
  image,     // a 2D texture the size of the viewport, sampled at the same pixel
  equirect,  // an equirectangular environment image, sampled along the rest-frame direction
};

struct SkyPassParams {
  physics::SkyView view;  // how pixels of the bound viewport map to directions
  SkySource source = SkySource::cube;
  GLuint texture = 0;           // GL_TEXTURE_CUBE_MAP for cube, else GL_TEXTURE_2D
  glm::dvec3 lookup_beta{0.0};  // observed -> rest direction before the lookup
  glm::dvec3 effect_beta{0.0};  // the observer's velocity, for D
  bool doppler = false;
  bool searchlight = false;
  // Moving bodies: the source's alpha is the source's own Doppler factor (scene_pass.h), which
  // multiplies the observer's.
  bool source_factor = false;
  GLuint doppler_table = 0;  // GL_TEXTURE_2D, n x 3 RGB32F (rows: matrix columns)
  double log_d_min = 0.0, log_d_max = 0.0;
  int doppler_table_size = 0;
  double exposure_scale = 1.0;  // 2^EV
  Tonemap tonemap = Tonemap::none;
  glm::vec4 outside_color{0.0f, 0.0f, 0.0f, 0.0f};  // fisheye pixels beyond its disc
};

class SkyPass {
 public:
  static Result<SkyPass> create(const gl::Api& gl);
  // Draws the bound framebuffer's whole viewport. Sets the GL state it needs (no depth test or
  // writes, no blending, no culling) and leaves program and vertex array unbound.
  void draw(const gl::Api& gl, const SkyPassParams& params) const;

 private:
  gl::Program program_;
  gl::VertexArray vao_;
  struct Locations;
  std::shared_ptr<const Locations> loc_;
};

}  // namespace terrell::pipeline
