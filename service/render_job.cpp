// Terrell service: request -> image bytes (see render_job.h).
#include "service/render_job.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>

#include "renderer/core/clock.h"

namespace terrell::service {

namespace {

// The decoded environment of the last request on this thread, keyed by its encoded bytes: the
// frames of a batch share one buffer, so it is decoded once per batch (and per worker).
struct EnvironmentCache {
  std::shared_ptr<const std::vector<std::uint8_t>> bytes;
  std::shared_ptr<const image::ImageF> image;
};

Result<std::shared_ptr<const image::ImageF>> decode_environment(
    const std::shared_ptr<const std::vector<std::uint8_t>>& bytes, const api::Limits& limits) {
  thread_local EnvironmentCache cache;
  if (cache.bytes == bytes && cache.image) return cache.image;
  auto decoded = image::decodef(*bytes, limits.max_environment_pixels);
  if (!decoded) {
    Error e = decoded.error();
    e.message = "scene.background.environment: " + e.message;
    e.field = "scene.background.environment";
    if (e.code != ErrorCode::limit_exceeded) e.code = ErrorCode::invalid_argument;
    return e;
  }
  // RGBA, linear: 8-bit formats (PNG, JPEG) hold sRGB-encoded values.
  const auto& b = *bytes;
  const bool srgb = (b.size() > 4 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') ||
                    (b.size() > 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF);
  auto out = std::make_shared<image::ImageF>();
  out->width = decoded->width;
  out->height = decoded->height;
  out->channels = 4;
  const auto n = static_cast<std::size_t>(out->width) * static_cast<std::size_t>(out->height);
  out->pixels.resize(n * 4);
  const auto c = static_cast<std::size_t>(decoded->channels);
  for (std::size_t i = 0; i < n; ++i) {
    const float* src = decoded->pixels.data() + i * c;
    float* dst = out->pixels.data() + i * 4;
    for (std::size_t k = 0; k < 3; ++k) {
      float v = c >= 3 ? src[k] : src[0];
      if (!std::isfinite(v) || v < 0.0f) v = 0.0f;  // NaN/Inf/negative radiance: nothing
      dst[k] = srgb ? image::srgb_to_linear(std::min(v, 1.0f)) : v;
    }
    dst[3] = 1.0f;
  }
  cache.bytes = bytes;
  cache.image = out;
  return std::shared_ptr<const image::ImageF>(out);
}

}  // namespace

Result<RenderedFrame> render_frame(pipeline::Renderer& renderer,
                                   const pipeline::UploadedScene& scene,
                                   const api::RenderRequest& request, const api::Limits& limits,
                                   const StopToken& stop) {
  if (auto st = api::validate(request, limits); !st) return st.error();
  auto view = api::resolve_view(request, scene.scene());
  if (!view) return view.error();
  auto motion = api::resolve_motion(request, scene.scene());
  if (!motion) return motion.error();
  pipeline::RenderSettings settings;
  settings.motion = std::move(*motion);
  settings.method = request.render.method;
  settings.face_size = request.render.face_size;
  settings.tessellation = request.render.tessellation;
  settings.linear_float = request.image.format == api::ImageFormat::exr;
  settings.effects = request.render.effects;
  settings.illuminant_k = request.render.illuminant_k;
  settings.polygon_subdivision = request.render.polygon_subdivision;
  settings.sky_reuse = request.render.sky_reuse;
  settings.exposure_ev = request.image.exposure;
  settings.tonemap = request.image.tonemap;
  settings.doppler_channel = request.image.doppler_channel;
  const api::BackgroundRequest& bg = request.background;
  settings.background.kind = bg.kind;
  settings.background.color = glm::vec3(bg.color);
  settings.background.star_count = bg.star_count;
  settings.background.star_seed = bg.star_seed;
  settings.background.star_brightness = static_cast<float>(bg.star_brightness);
  if (bg.kind == pipeline::Background::Kind::environment) {
    auto env = decode_environment(bg.environment, limits);
    if (!env) return env.error();
    settings.background.environment = *env;
  }
  auto frame = renderer.render(scene.gpu(), *view, settings, stop);
  if (!frame) return frame.error();
  if (!frame->doppler.empty() && frame->is_float) {
    // RGBA + D per pixel.
    image::ImageF& f = frame->linear;
    const std::size_t n = frame->doppler.size();
    std::vector<float> five(n * 5);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < 4; ++k) five[i * 5 + k] = f.pixels[i * 4 + k];
      five[i * 5 + 4] = frame->doppler[i];
    }
    f.pixels = std::move(five);
    f.channels = 5;
  }

  RenderedFrame rendered;
  rendered.frame = std::move(*frame);
  rendered.format = request.image.format;
  rendered.png.compression_level = request.image.png_level;
  rendered.exr.compression = request.image.exr_compression;
  rendered.view = *view;
  return rendered;
}

std::uint64_t sky_place(const std::string& scene_key, const api::RenderRequest& r) {
  if (!r.render.sky_reuse || !r.motions.empty()) return 0;
  char text[256];
  const glm::dvec3 p = r.observer.position.value_or(glm::dvec3(0.0));
  const glm::dvec3 c = r.background.kind == pipeline::Background::Kind::color ? r.background.color
                                                                              : glm::dvec3(-1.0);
  std::snprintf(text, sizeof text, "|%d|%.17g|%.17g|%.17g|%d|%.9g|%.9g|%.9g",
                r.observer.position ? 1 : 0, p.x, p.y, p.z, static_cast<int>(r.background.kind),
                c.x, c.y, c.z);
  const std::uint64_t h = std::hash<std::string>{}(scene_key + text);
  return h == 0 ? 1 : h;
}

Result<RenderOutput> encode_frame(RenderedFrame&& rendered) {
  const pipeline::Frame& frame = rendered.frame;
  RenderOutput out;
  out.format = rendered.format;
  out.view = rendered.view;
  out.face_size = frame.face_size;
  out.tessellation = frame.tessellation;
  out.tiles = {frame.sky_cached, frame.tiles_rendered, frame.tiles_reused};
  out.timings = frame.timings;
  const auto t0 = Clock::now();
  Result<std::vector<std::uint8_t>> bytes = out.format == api::ImageFormat::png
                                                ? image::encode_png(frame.srgb, rendered.png)
                                                : image::encode_exr(frame.linear, rendered.exr);
  if (!bytes) return bytes.error();
  out.bytes = std::move(*bytes);
  out.timings.encode = ms_since(t0);
  out.timings.total += out.timings.encode;
  return out;
}

Result<RenderOutput> render_to_image(pipeline::Renderer& renderer,
                                     const pipeline::UploadedScene& scene,
                                     const api::RenderRequest& request, const api::Limits& limits) {
  auto rendered = render_frame(renderer, scene, request, limits);
  if (!rendered) return rendered.error();
  return encode_frame(std::move(*rendered));
}

}  // namespace terrell::service
