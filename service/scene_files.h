// Terrell service: reading a scene named on the command line into a FileSet. The folder of
// the .gltf/.glb (and its sub-folders, bounded in depth, count and bytes) is read up front; the
// loader then resolves URIs only inside that set.
#pragma once

#include <string>

#include "renderer/core/result.h"
#include "renderer/scene/loader.h"

namespace terrell::service {

struct SceneFiles {
  scene::FileSet files;
  std::string main_file;  // key of the .gltf/.glb in `files`
};

Result<SceneFiles> read_scene_files(const std::string& path, std::size_t max_bytes = 512u << 20);

}  // namespace terrell::service
