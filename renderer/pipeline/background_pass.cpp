// Terrell pipeline: the background pass (see background_pass.h).
#include "renderer/pipeline/background_pass.h"

#include <cmath>
#include <cstring>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

namespace terrell::pipeline {

Result<BackgroundPass> BackgroundPass::create(const gl::Api& gl) {
  auto stars = StarPass::create(gl);
  if (!stars) return stars.error();
  BackgroundPass pass;
  pass.stars_ = std::move(*stars);
  return pass;
}

Status BackgroundPass::upload_environment(const gl::Api& gl,
                                          const std::shared_ptr<const image::ImageF>& source) {
  const image::ImageF& img = *source;
  if (img.channels != 4) {
    return make_error(ErrorCode::invalid_argument, "environment image must be RGBA",
                      "scene.background");
  }
  gl::Texture texture = gl::make_texture(gl);
  gl.BindTexture(GL_TEXTURE_2D, texture.id());
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // Rows top to bottom in memory; GL's t = 0 is the first row: flip t in the shader's latitude
  // instead of the data (v = 0.5 + lat / pi puts +90 degrees at t = 1, the last row), so upload
  // bottom row first.
  std::vector<float> flipped(img.pixels.size());
  const std::size_t row = static_cast<std::size_t>(img.width) * 4;
  for (int y = 0; y < img.height; ++y) {
    std::memcpy(flipped.data() + static_cast<std::size_t>(y) * row,
                img.pixels.data() + static_cast<std::size_t>(img.height - 1 - y) * row,
                row * sizeof(float));
  }
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA16F, img.width, img.height, 0, GL_RGBA, GL_FLOAT,
                flipped.data());
  gl.GenerateMipmap(GL_TEXTURE_2D);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  gl.BindTexture(GL_TEXTURE_2D, 0);
  environment_.set(source, std::move(texture));
  return gl::check_errors(gl, "environment upload");
}

Status BackgroundPass::draw(const gl::Api& gl, const SkyPass& sky, const Background& bg,
                            const SkyCamera& camera, const glm::dvec3& beta, glm::vec4 clear) {
  gl.ClearColor(clear.r, clear.g, clear.b, clear.a);
  gl.ClearDepth(1.0);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  if (bg.kind == Background::Kind::environment && bg.environment) {
    if (!environment_.holds(bg.environment)) {
      if (auto st = upload_environment(gl, bg.environment); !st) return st;
    }
    SkyPassParams p;
    p.view.projection = physics::Projection::perspective;
    p.view.orientation = camera.orientation;
    p.view.fov_y = camera.fov_y;
    p.view.width = camera.width;
    p.view.height = camera.height;
    p.source = SkySource::equirect;
    p.texture = environment_.value().id();
    p.lookup_beta = beta;
    sky.draw(gl, p);
  } else if (bg.kind == Background::Kind::stars) {
    stars_.set_field(gl, bg.star_count, bg.star_seed);
    StarPassParams p;
    const double aspect = static_cast<double>(camera.width) / camera.height;
    const glm::dmat4 proj = glm::perspective(camera.fov_y, aspect, 0.05, 10.0);
    p.view_proj = glm::mat4(proj * glm::mat4_cast(glm::conjugate(camera.orientation)));
    const double t = std::tan(0.5 * camera.fov_y);
    p.tan_half = glm::vec2(static_cast<float>(t * aspect), static_cast<float>(t));
    p.viewport = glm::vec2(static_cast<float>(camera.width), static_cast<float>(camera.height));
    p.beta = glm::vec3(beta);
    p.brightness = bg.star_brightness;
    stars_.draw(gl, p);
  }
  return gl::check_errors(gl, "background");
}

}  // namespace terrell::pipeline
