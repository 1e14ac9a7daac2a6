// Terrell scene loader: tinygltf's file system over the FileSet (see fileset_callbacks.h).

#include "renderer/scene/fileset_callbacks.h"

namespace terrell::scene::detail {

bool fs_file_exists(const std::string& path, void* user) {
  const auto* ctx = static_cast<const FsContext*>(user);
  return ctx->aliases->count(path) != 0;
}

std::string fs_expand_path(const std::string& path, void*) { return path; }

bool fs_read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                        void* user) {
  const auto* ctx = static_cast<const FsContext*>(user);
  const auto alias = ctx->aliases->find(path);
  if (alias == ctx->aliases->end()) {
    if (err) *err += "'" + path + "' is not among the uploaded files";
    return false;
  }
  const auto file = ctx->files->find(alias->second);
  if (file == ctx->files->end()) {
    if (err) *err += "'" + path + "' is not among the uploaded files";
    return false;
  }
  out->assign(file->second.begin(), file->second.end());
  return true;
}

bool fs_write_whole_file(std::string* err, const std::string&, const std::vector<unsigned char>&,
                         void*) {
  if (err) *err += "writing files is disabled";
  return false;
}

}  // namespace terrell::scene::detail
