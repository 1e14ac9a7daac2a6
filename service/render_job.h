// Terrell service: one render from request to encoded bytes, the code path the CLI, the batch
// runner and the HTTP service share (the same request gives the same bytes, when it renders
// fresh: render.sky_reuse off, or the first frame at its place).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "api/render_request.h"
#include "renderer/image/image.h"
#include "renderer/pipeline/renderer.h"
#include "renderer/pipeline/uploaded_scene.h"

namespace terrell::service {

struct RenderOutput {
  std::vector<std::uint8_t> bytes;  // PNG or EXR
  api::ImageFormat format = api::ImageFormat::png;
  pipeline::StageTimings timings;  // encode and total include the encoding
  pipeline::View view;             // the view actually rendered (defaults resolved)
  int face_size = 0;
  int tessellation = 0;
  pipeline::TileCounts tiles;
};

// A frame rendered and read back but not yet encoded: what the GL thread hands on, so that
// encoding (any thread) overlaps the GL thread's next frame.
struct RenderedFrame {
  pipeline::Frame frame;
  api::ImageFormat format = api::ImageFormat::png;
  image::PngOptions png;  // the request's image.png_level
  image::ExrOptions exr;  // the request's image.exr_compression
  pipeline::View view;    // the view actually rendered (defaults resolved)
};

// Validates, resolves and renders. The renderer's context must be current. `stop` ends the
// render early (deadline_exceeded) when it fires.
Result<RenderedFrame> render_frame(pipeline::Renderer& renderer,
                                   const pipeline::UploadedScene& scene,
                                   const api::RenderRequest& request,
                                   const api::Limits& limits = {}, const StopToken& stop = {});
// Where a request's rest-frame sky is, as far as the request says (the scene, the eye when given,
// the background), hashed: requests with the same place can share a worker's sky cache. 0 when
// the request does not reuse the sky (render.sky_reuse off).
std::uint64_t sky_place(const std::string& scene_key, const api::RenderRequest& request);

// Encodes a rendered frame (PNG or EXR); needs no GL context.
Result<RenderOutput> encode_frame(RenderedFrame&& rendered);

// render_frame then encode_frame on this thread. The renderer's context must be current.
Result<RenderOutput> render_to_image(pipeline::Renderer& renderer,
                                     const pipeline::UploadedScene& scene,
                                     const api::RenderRequest& request,
                                     const api::Limits& limits = {});

}  // namespace terrell::service
