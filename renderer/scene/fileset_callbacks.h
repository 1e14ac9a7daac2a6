// Terrell scene loader, internal: tinygltf's file-system callbacks (tinygltf::FsCallbacks). The
// FileSet is the only file system, seen through the alias map check_uris returns (uri_policy.h);
// nothing is read from disk, and writing is refused.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "renderer/scene/loader.h"

namespace terrell::scene::detail {

struct FsContext {
  const FileSet* files = nullptr;
  const std::map<std::string, std::string>* aliases = nullptr;
};

// `user` is an FsContext.
bool fs_file_exists(const std::string& path, void* user);
std::string fs_expand_path(const std::string& path, void*);
bool fs_read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                        void* user);
bool fs_write_whole_file(std::string* err, const std::string&, const std::vector<unsigned char>&,
                         void*);

}  // namespace terrell::scene::detail
