// Terrell service: reading a scene named on the command line into a FileSet. Only what the glTF
// itself names is read: the main file, then exactly the buffers and images its URIs name
// (scene::referenced_files), each resolved by the service's URI policy inside the main file's
// folder (a symbolic link that leads out of it is refused) and read by read_regular_file, so a
// FIFO, a device or a pseudo file cannot block it. Nothing else in the folder is opened.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/loader.h"

namespace terrell::service {

struct SceneFiles {
  scene::FileSet files;
  std::string main_file;  // key of the .gltf/.glb in `files`
};

// How a file is read: read_regular_file (file_io.h) unless a test counts the calls.
using FileReader = std::function<Result<std::vector<std::uint8_t>>(const std::filesystem::path&,
                                                                   std::uint64_t max_bytes)>;

// The scene at `path` (a .gltf or .glb) and the files it names, at most `max_bytes` in all.
// Errors name the file or the URI (and its glTF field): a referenced file that is missing is
// not_found, one that cannot be read io, the sum over max_bytes limit_exceeded.
Result<SceneFiles> read_scene_files(const std::string& path,
                                    std::uint64_t max_bytes = scene::LoadLimits{}.max_total_bytes,
                                    const FileReader& read = {});

}  // namespace terrell::service
