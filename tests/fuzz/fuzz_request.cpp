// Terrell fuzz target: request parsing. Each input is tried as every JSON body the service parses
// (render, scene upload, batch) and as a multipart/form-data body with the boundary
// "terrellfuzz" (render and batch from its parts). A request that parses is validated, and a
// scene it carries is loaded, as the service would.
#include <cstddef>
#include <cstdint>
#include <string>

#include "api/batch_request_json.h"
#include "api/multipart.h"
#include "api/multipart_request.h"
#include "api/render_request.h"
#include "api/render_request_json.h"
#include "renderer/scene/loader.h"

namespace {

terrell::api::JsonLimits json_limits() {
  terrell::api::JsonLimits l;
  l.max_frames = 256;
  l.max_scene_bytes = 4u << 20;
  return l;
}

void load(const terrell::api::SceneSpec& spec) {
  if (spec.kind != terrell::api::SceneSpec::Kind::files) return;
  terrell::scene::LoadOptions options;
  options.main_file = spec.main_file;
  options.limits.max_total_bytes = 4u << 20;
  options.limits.max_vertices = 1u << 20;
  options.limits.max_triangles = 1u << 20;
  options.limits.max_texture_dimension = 512;
  options.limits.max_decoded_texture_bytes = 8u << 20;
  (void)terrell::scene::load_gltf(spec.files, options);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string body(reinterpret_cast<const char*>(data), size);
  const terrell::api::JsonLimits limits = json_limits();
  bool malformed = false;
  if (auto r = terrell::api::parse_render_json(body, limits, &malformed)) {
    (void)terrell::api::validate(r->request);
    load(r->scene);
  }
  if (auto s = terrell::api::parse_scene_json(body, limits, &malformed)) load(*s);
  if (auto b = terrell::api::parse_batch_json(body, limits, &malformed)) {
    for (const auto& f : b->frames) (void)terrell::api::validate(f);
  }
  auto parts = terrell::api::parse_multipart("multipart/form-data; boundary=terrellfuzz", body, 64);
  if (parts) {
    if (auto r = terrell::api::render_body_from_parts(*parts, limits, &malformed)) {
      (void)terrell::api::validate(r->request);
      load(r->scene);
    }
    (void)terrell::api::batch_body_from_parts(*parts, limits, &malformed);
    (void)terrell::api::scene_from_parts(*parts);
  }
  // The Content-Type header is user input too.
  (void)terrell::api::parse_multipart(body.substr(0, 256), "--x\r\n\r\n--x--\r\n", 4);
  return 0;
}
