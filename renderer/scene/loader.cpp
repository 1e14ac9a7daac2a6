// Terrell scene loader: glTF 2.0 from an in-memory FileSet into scene::Scene.
//
// Pipeline (each stage only runs when the previous one passed):
//   1. pick the main file, check the GLB container (main_file.h), parse the JSON with nlohmann;
//   2. pre-scan the JSON: integer fields representable, URIs safe and present in the set,
//      extensionsRequired supported (tinygltf 2.7 truncates out-of-range integers and reads
//      images from unchecked bufferViews, so this has to happen before tinygltf runs;
//      gltf_prescan.h, uri_policy.h);
//   3. tinygltf parses the document with file-system callbacks that only see the FileSet and an
//      image loader that checks dimensions and the decoded-bytes budget before decoding
//      (fileset_callbacks.h, images.h);
//   4. every index and byte range is validated (checked 64-bit arithmetic) before any data is
//      read, then accessors are decoded into plain float / uint32 arrays (accessors.h), and
//      textures, materials, meshes and lights are converted (textures.h, materials.h, meshes.h,
//      lights.h);
//   5. the node hierarchy is walked (cycles, two parents, depth) into instances, lights and
//      cameras in world space (cameras.h, nodes.h).
// Nothing is ever read from disk or the network.

#include "renderer/scene/loader.h"

#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "renderer/scene/accessors.h"
#include "renderer/scene/cameras.h"
#include "renderer/scene/fileset_callbacks.h"
#include "renderer/scene/gltf_errors.h"
#include "renderer/scene/gltf_prescan.h"
#include "renderer/scene/gltf_values.h"
#include "renderer/scene/images.h"
#include "renderer/scene/lights.h"
#include "renderer/scene/main_file.h"
#include "renderer/scene/materials.h"
#include "renderer/scene/meshes.h"
#include "renderer/scene/nodes.h"
#include "renderer/scene/textures.h"
#include "renderer/scene/tinygltf_config.h"
#include "renderer/scene/uri_policy.h"

namespace terrell::scene {

namespace {

using detail::build_hierarchy;
using detail::check_extensions;
using detail::check_integer_fields;
using detail::check_references;
using detail::check_uris;
using detail::convert_cameras;
using detail::convert_materials;
using detail::convert_meshes;
using detail::convert_textures;
using detail::fs_expand_path;
using detail::fs_file_exists;
using detail::fs_read_whole_file;
using detail::fs_write_whole_file;
using detail::FsContext;
using detail::ImageContext;
using detail::json;
using detail::json_parse_error;
using detail::load_image;
using detail::parse_lights;
using detail::parse_main_file;
using detail::pick_main_file;
using detail::validate_accessor;
using detail::validate_buffer_views;

// Splits tinygltf's newline-separated messages into warnings.
void append_lines(const std::string& text, const std::string& prefix,
                  std::vector<std::string>& out) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(prefix + line);
  }
}

// The main file's JSON document, parsed: an object, or the error naming why not.
Result<json> parse_document(const detail::MainFile& main) {
  json doc = json::parse(main.json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return json_parse_error(main.json_text, main.name);
  if (!doc.is_object()) {
    return make_error(ErrorCode::invalid_scene,
                      main.name + ": not a glTF JSON document (JSON parse error)", main.name);
  }
  return doc;
}

}  // namespace

Result<std::vector<FileReference>> referenced_files(const std::string& main_name,
                                                    const std::vector<std::uint8_t>& bytes) {
  auto main = parse_main_file(main_name, bytes);
  if (!main) return main.error();
  auto doc = parse_document(*main);
  if (!doc) return doc.error();
  return detail::external_references(*doc);
}

Result<Scene> load_gltf(const FileSet& files, const LoadOptions& options) {
  const LoadLimits& limits = options.limits;
  std::uint64_t total_bytes = 0;
  for (const auto& [name, bytes] : files) total_bytes += bytes.size();
  if (total_bytes > limits.max_total_bytes) {
    return make_error(
        ErrorCode::limit_exceeded,
        "the uploaded files hold " + std::to_string(total_bytes) +
            " bytes, over max_total_bytes = " + std::to_string(limits.max_total_bytes));
  }
  auto main = pick_main_file(files, options);
  if (!main) return main.error();
  if (main->bytes->size() > std::numeric_limits<unsigned int>::max()) {
    return make_error(ErrorCode::limit_exceeded, "the main file is 4 GiB or larger", main->name);
  }

  // 1-2. JSON pre-scan.
  auto parsed = parse_document(*main);
  if (!parsed) return parsed.error();
  const json& doc = *parsed;
  Scene scene;
  TERRELL_TRY(check_extensions(doc, scene.warnings));
  TERRELL_TRY(check_integer_fields(doc));
  auto aliases = check_uris(doc, files);
  if (!aliases) return aliases.error();
  TERRELL_TRY(check_references(doc));

  // 3. tinygltf, confined to the FileSet.
  FsContext fs_ctx{&files, &*aliases};
  tinygltf::Model model;
  ImageContext image_ctx;
  image_ctx.limits = &limits;
  image_ctx.options = &options;
  image_ctx.model = &model;
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks(
      {&fs_file_exists, &fs_expand_path, &fs_read_whole_file, &fs_write_whole_file, &fs_ctx});
  loader.SetImageLoader(&load_image, &image_ctx);
  std::string err, warn;
  const bool ok =
      main->binary
          ? loader.LoadBinaryFromMemory(&model, &err, &warn, main->bytes->data(),
                                        static_cast<unsigned int>(main->bytes->size()), "")
          : loader.LoadASCIIFromString(&model, &err, &warn, main->json_text.data(),
                                       static_cast<unsigned int>(main->json_text.size()), "");
  if (image_ctx.error) return *image_ctx.error;
  if (!ok) {
    while (!err.empty() && err.back() == '\n') err.pop_back();
    return make_error(ErrorCode::invalid_scene, main->name + ": tinygltf: " + err, main->name);
  }
  append_lines(warn, "tinygltf: ", scene.warnings);
  scene.warnings.insert(scene.warnings.end(), image_ctx.warnings.begin(), image_ctx.warnings.end());

  const auto stopped = [&] {
    return make_error(ErrorCode::deadline_exceeded,
                      "the request's deadline passed while the scene was loaded", main->name);
  };
  if (options.stop.stop_requested()) return stopped();

  // 4. Validate ranges, then decode.
  TERRELL_TRY(validate_buffer_views(model));
  for (std::size_t i = 0; i < model.accessors.size(); ++i) {
    TERRELL_TRY(validate_accessor(model, i, limits));
  }
  TERRELL_TRY(convert_textures(model, scene));
  TERRELL_TRY(convert_materials(model, doc, scene));
  TERRELL_TRY(convert_meshes(model, limits, scene));
  if (options.stop.stop_requested()) return stopped();
  auto lights = parse_lights(doc);
  if (!lights) return lights.error();

  // 5. Hierarchy.
  auto cameras = convert_cameras(model, doc, scene.warnings);
  if (!cameras) return cameras.error();
  TERRELL_TRY(build_hierarchy(model, doc, options, *lights, *cameras, scene));

  scene.bounds = compute_bounds(scene);
  compute_stats(scene);
  scene.stats.nodes = model.nodes.size();
  scene.stats.bytes = static_cast<std::size_t>(total_bytes);
  if (scene.stats.triangles > limits.max_triangles) {
    return make_error(
        ErrorCode::limit_exceeded,
        "the scene draws " + std::to_string(scene.stats.triangles) +
            " triangles, over max_triangles = " + std::to_string(limits.max_triangles));
  }
  return scene;
}

}  // namespace terrell::scene
