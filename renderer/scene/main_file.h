// Terrell scene loader, internal: which file of the FileSet is the glTF (LoadOptions::main_file,
// or else the only .gltf/.glb name, file_names.h), and the JSON text inside it; a GLB's container
// (header, JSON chunk, optional BIN chunk) is checked here.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/loader.h"

namespace terrell::scene::detail {

struct MainFile {
  std::string name;
  const std::vector<std::uint8_t>* bytes = nullptr;
  bool binary = false;
  std::string json_text;
};

// The main file `name` with `bytes` (which must outlive the result): its GLB container checked,
// its JSON text.
Result<MainFile> parse_main_file(const std::string& name, const std::vector<std::uint8_t>& bytes);

Result<MainFile> pick_main_file(const FileSet& files, const LoadOptions& options);

}  // namespace terrell::scene::detail
