// Terrell api: request -> image bytes (see render_job.h).
#include "api/render_job.h"

#include <chrono>

#include <nlohmann/json.hpp>

namespace terrell::api {

Result<RenderOutput> render_to_image(pipeline::Renderer& renderer, const pipeline::GpuScene& scene,
                                     const RenderRequest& request, const Limits& limits) {
  if (auto st = validate(request, limits); !st) return st.error();
  auto view = resolve_view(request, *scene.scene);
  if (!view) return view.error();
  pipeline::RenderSettings settings;
  settings.method = request.render.method;
  settings.face_size = request.render.face_size;
  settings.tessellation = request.render.tessellation;
  settings.linear_float = request.image.format == ImageFormat::exr;
  auto frame = renderer.render(scene, *view, settings);
  if (!frame) return frame.error();

  RenderOutput out;
  out.format = request.image.format;
  out.view = *view;
  out.face_size = frame->face_size;
  out.tessellation = frame->tessellation;
  out.timings = frame->timings;
  const auto t0 = std::chrono::steady_clock::now();
  Result<std::vector<std::uint8_t>> bytes = out.format == ImageFormat::png
                                                ? image::encode_png(frame->srgb)
                                                : image::encode_exr(frame->linear);
  if (!bytes) return bytes.error();
  out.bytes = std::move(*bytes);
  out.timings.encode =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  out.timings.total += out.timings.encode;
  return out;
}

std::string timings_json(const pipeline::StageTimings& t) {
  nlohmann::ordered_json j;
  j["faces_render"] = t.faces_render;
  j["faces_transfer"] = t.faces_transfer;
  j["sphere"] = t.sphere;
  j["readback"] = t.readback;
  j["encode"] = t.encode;
  j["total"] = t.total;
  return j.dump();
}

}  // namespace terrell::api
