// Terrell service: scene files from disk for the CLI (see scene_files.h).
#include "service/scene_files.h"

#include <filesystem>
#include <fstream>
#include <iterator>

namespace terrell::service {

namespace fs = std::filesystem;

Result<SceneFiles> read_scene_files(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  const fs::path main(path);
  if (!fs::is_regular_file(main, ec)) {
    return make_error(ErrorCode::not_found, "scene file '" + path + "' does not exist", "scene");
  }
  const std::string ext = main.extension().string();
  if (ext != ".gltf" && ext != ".glb") {
    return make_error(ErrorCode::invalid_argument,
                      "scene must be a .gltf or .glb file (got '" + path + "')", "scene");
  }
  SceneFiles out;
  out.main_file = main.filename().string();
  const fs::path dir = main.has_parent_path() ? main.parent_path() : fs::path(".");
  std::size_t total = 0, count = 0;
  auto read_one = [&](const fs::path& p, const std::string& key) -> Status {
    const auto size = fs::file_size(p, ec);
    if (ec) return {};
    if (total + size > max_bytes || ++count > 10000) {
      return make_error(
          ErrorCode::limit_exceeded,
          "the scene's folder holds more than " + std::to_string(max_bytes) + " bytes", "scene");
    }
    std::ifstream in(p, std::ios::binary);
    if (!in) return {};
    out.files[key] = std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
    total += size;
    return {};
  };
  if (auto st = read_one(main, out.main_file); !st) return st.error();
  fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    if (it.depth() > 3) {
      it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file(ec)) continue;
    const std::string key = fs::relative(it->path(), dir, ec).generic_string();
    if (ec || key == out.main_file) continue;
    const std::string e = it->path().extension().string();
    if (e == ".gltf" || e == ".glb") continue;  // other scenes in the same folder are not ours
    if (auto st = read_one(it->path(), key); !st) return st.error();
  }
  return out;
}

}  // namespace terrell::service
