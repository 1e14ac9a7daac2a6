// Terrell service: scene files from disk for the CLI (see scene_files.h).
#include "service/scene_files.h"

#include <set>
#include <system_error>

#include "renderer/scene/file_names.h"
#include "service/file_io.h"

namespace terrell::service {

namespace fs = std::filesystem;

namespace {

// Whether `p` (after symbolic links) lies inside the folder `dir` (canonical).
bool inside(const fs::path& dir, const fs::path& p) {
  std::error_code ec;
  const fs::path real = fs::weakly_canonical(p, ec);
  if (ec) return false;
  const fs::path rel = real.lexically_relative(dir);
  return !rel.empty() && *rel.begin() != "..";
}

}  // namespace

Result<SceneFiles> read_scene_files(const std::string& path, std::uint64_t max_bytes,
                                    const FileReader& reader) {
  const FileReader read = reader ? reader : FileReader(read_regular_file);
  const fs::path main(path);
  if (!scene::is_gltf_name(main.filename().string())) {
    return make_error(ErrorCode::invalid_argument,
                      "scene must be a .gltf or .glb file (got '" + path + "')", "scene");
  }
  SceneFiles out;
  out.main_file = main.filename().string();
  auto bytes = read(main, max_bytes);
  if (!bytes) {
    return make_error(bytes.error().code, "'" + path + "' " + bytes.error().message, "scene");
  }
  std::uint64_t total = bytes->size();
  auto refs = scene::referenced_files(out.main_file, *bytes);
  out.files[out.main_file] = std::move(*bytes);
  if (!refs) return refs.error();

  std::error_code ec;
  const fs::path dir = fs::canonical(main.has_parent_path() ? main.parent_path() : ".", ec);
  if (ec) {
    return make_error(ErrorCode::io, "cannot resolve the folder of '" + path + "': " + ec.message(),
                      "scene");
  }
  std::set<std::string> done = {out.main_file};
  for (const scene::FileReference& ref : *refs) {
    if (!done.insert(ref.key).second) continue;
    const std::string where = ref.field + " '" + ref.uri + "'";
    const fs::path file = dir / fs::path(ref.key);
    if (!inside(dir, file)) {
      return make_error(ErrorCode::invalid_scene,
                        where + " leads out of the scene's folder (a symbolic link)", ref.field);
    }
    auto data = read(file, max_bytes - total);
    if (!data) {
      Error e = data.error();
      e.field = ref.field;
      if (e.code == ErrorCode::not_found) {
        e.message = where + " names a file that is not beside the scene (" + file.string() +
                    " does not exist)";
      } else {
        e.message = where + " (" + file.string() + ") " + e.message;
        if (e.code == ErrorCode::limit_exceeded) {
          e.message +=
              "; the scene's files may hold " + std::to_string(max_bytes) + " bytes in all";
        }
      }
      return e;
    }
    total += data->size();
    out.files[ref.key] = std::move(*data);
  }
  return out;
}

}  // namespace terrell::service
