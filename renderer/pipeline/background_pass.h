// Terrell pipeline: the background pass. Clears the bound framebuffer (within the scissor) to
// the background colour and draws what the background shows where the scene has no geometry:
// an equirectangular environment image (through the sky pass) or the star field (StarPass),
// aberrated by a velocity (0 in the rest frame), for a perspective camera.
#pragma once

#include <memory>

#include <glm/glm.hpp>

#include "renderer/core/result.h"
#include "renderer/gl/objects.h"
#include "renderer/image/image.h"
#include "renderer/pipeline/frame.h"
#include "renderer/pipeline/memo.h"
#include "renderer/pipeline/sky_camera.h"
#include "renderer/pipeline/sky_pass.h"
#include "renderer/pipeline/star_pass.h"

namespace terrell::pipeline {

class BackgroundPass {
 public:
  static Result<BackgroundPass> create(const gl::Api& gl);

  // `sky` draws the environment image; `beta` aberrates it and the stars; `clear` is the colour.
  Status draw(const gl::Api& gl, const SkyPass& sky, const Background& background,
              const SkyCamera& camera, const glm::dvec3& beta, glm::vec4 clear);

 private:
  // The environment image as a mipmapped half-float texture, uploaded once per image.
  Status upload_environment(const gl::Api& gl, const std::shared_ptr<const image::ImageF>& image);

  StarPass stars_;
  Memo<std::shared_ptr<const image::ImageF>, gl::Texture> environment_;
};

}  // namespace terrell::pipeline
