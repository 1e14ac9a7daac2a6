// Terrell service: a batch's spec.json, what the runner needs to render it: its id and creation
// time, its scene's file list and every frame as the api's render JSON (api::to_json_value, read
// back with api::read_render_json), the body a client would post for that frame. An environment
// background's bytes are not in it: the batch folder keeps them once (kEnvironmentFile), and
// the frames name that file.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "api/render_request.h"
#include "api/request_bodies.h"

namespace terrell::service {

// A batch's environment background image (scene.background.environment), stored once.
inline constexpr const char* kEnvironmentFile = "environment.bin";

struct BatchSpec {
  std::int64_t created_at_ns = 0;
  std::string owner;  // the principal that made it ("" without tokens)
  bool scene_builtin = true;
  std::string scene_main_file;
  std::vector<std::string> scene_files;  // keys under scene/, checked with safe_key()
  // Per frame; an environment background names kEnvironmentFile and has no bytes yet.
  std::vector<api::RenderRequest> requests;
};

// The spec.json text of a new batch, created now. `scene` is the batch's own copy of its scene
// (a stored scene id resolved to its files); `owner` the principal that made it.
std::string make_spec(const std::string& id, const api::BatchBody& body,
                      const api::SceneSpec& scene, const std::string& owner = {});

// Reads spec.json back; throws (std::exception) on a malformed spec or one that names another
// id. Specs of version 1, which had their own layout of a frame, are read too.
BatchSpec read_spec(const std::string& text, const std::string& id);

// JSON has no NaN or infinity: a request that carries one cannot be persisted.
std::optional<std::string> non_finite_field(const api::RenderRequest& r);

}  // namespace terrell::service
