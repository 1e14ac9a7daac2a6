// Terrell scene loader: the main file and its GLB container (see main_file.h).

#include "renderer/scene/main_file.h"

#include <cstddef>
#include <cstring>
#include <limits>

#include "renderer/scene/file_names.h"
#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

namespace {

std::uint32_t read_u32_le(const std::uint8_t* p) {
  std::uint32_t v = 0;
  std::memcpy(&v, p, 4);
  return v;
}

}  // namespace

Result<MainFile> pick_main_file(const FileSet& files, const LoadOptions& options) {
  MainFile main;
  if (!options.main_file.empty()) {
    if (files.find(options.main_file) == files.end()) {
      return make_error(ErrorCode::not_found,
                        "main file '" + options.main_file + "' is not among the uploaded files",
                        "main_file");
    }
    main.name = options.main_file;
  } else {
    std::vector<std::string> candidates;
    for (const auto& [name, bytes] : files) {
      if (is_gltf_name(name)) candidates.push_back(name);
    }
    if (candidates.empty()) {
      return make_error(ErrorCode::not_found, "no .gltf or .glb file among the uploaded files",
                        "main_file");
    }
    if (candidates.size() > 1) {
      return make_error(
          ErrorCode::invalid_argument,
          std::to_string(candidates.size()) + " .gltf/.glb files were uploaded; name the main one",
          "main_file");
    }
    main.name = candidates.front();
  }
  return parse_main_file(main.name, files.at(main.name));
}

Result<MainFile> parse_main_file(const std::string& name, const std::vector<std::uint8_t>& b) {
  MainFile main;
  main.name = name;
  main.bytes = &b;
  main.binary = b.size() >= 4 && std::memcmp(b.data(), "glTF", 4) == 0;
  if (!main.binary) {
    main.json_text.assign(b.begin(), b.end());
    return main;
  }

  // GLB: 12-byte header, then a JSON chunk and an optional BIN chunk (8-byte chunk headers).
  const std::string field = main.name;
  if (b.size() < 20) return scene_error(field, "GLB file is shorter than its 20-byte header");
  if (b.size() > std::numeric_limits<std::uint32_t>::max()) {
    return scene_error(field, "GLB file is 4 GiB or larger", ErrorCode::limit_exceeded);
  }
  const std::uint32_t version = read_u32_le(b.data() + 4);
  const std::uint32_t length = read_u32_le(b.data() + 8);
  const std::uint32_t json_length = read_u32_le(b.data() + 12);
  const std::uint32_t json_type = read_u32_le(b.data() + 16);
  if (version != 2) {
    return scene_error(field, "GLB version " + std::to_string(version) + " is not 2",
                       ErrorCode::unsupported);
  }
  if (length > b.size()) {
    return scene_error(field, "GLB header length " + std::to_string(length) +
                                  " exceeds the file size " + std::to_string(b.size()));
  }
  if (json_type != 0x4E4F534Au) return scene_error(field, "first GLB chunk is not JSON");
  const std::uint64_t json_end = 20u + std::uint64_t{json_length};
  if (json_length == 0 || json_end > length) {
    return scene_error(field, "GLB JSON chunk length " + std::to_string(json_length) +
                                  " runs past the end of the file");
  }
  if (json_end != length) {
    if (json_end + 8 > length) return scene_error(field, "truncated GLB BIN chunk header");
    const std::uint64_t bin_length = read_u32_le(b.data() + json_end);
    if (json_end + 8 + bin_length > length) {
      return scene_error(field, "GLB BIN chunk length " + std::to_string(bin_length) +
                                    " runs past the end of the file");
    }
    if (bin_length < 4 || bin_length % 4 != 0) {
      return scene_error(field, "GLB BIN chunk length " + std::to_string(bin_length) +
                                    " is not a positive multiple of 4");
    }
  }
  main.json_text.assign(b.begin() + 20, b.begin() + static_cast<std::ptrdiff_t>(json_end));
  while (!main.json_text.empty() &&
         (main.json_text.back() == '\0' || main.json_text.back() == ' ')) {
    main.json_text.pop_back();
  }
  return main;
}

}  // namespace terrell::scene::detail
