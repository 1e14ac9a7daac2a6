// Terrell scene loader: glTF 2.0 (.gltf with data: URIs, .glb, or .gltf plus the files it
// names) from memory into scene::Scene. Nothing is read from the file system or the network:
// URIs are percent-decoded and resolved only inside the FileSet handed over.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/core/stop_token.h"
#include "renderer/scene/scene.h"

namespace terrell::scene {

// The scene's files by name (as a glTF URI names them, relative, '/' separated) -> bytes.
using FileSet = std::map<std::string, std::vector<std::uint8_t>>;

struct LoadLimits {
  std::size_t max_total_bytes = 512u << 20;  // sum of all files
  std::size_t max_nodes = 100000;
  std::size_t max_node_depth = 256;
  std::size_t max_primitives = 100000;
  std::size_t max_vertices = 20000000;               // over all primitives
  std::size_t max_triangles = 20000000;              // over all instances
  int max_texture_dimension = 8192;                  // width or height, checked before decoding
  std::size_t max_decoded_texture_bytes = 1u << 30;  // over all images, RGBA8
};

struct LoadOptions {
  std::string main_file;  // which file is the glTF; empty = the only .gltf/.glb in the set
  int scene = -1;         // which glTF scene; -1 = the file's default scene (or scene 0)
  LoadLimits limits;
  // Called before each image is decoded with the bytes decoding it will hold (its RGBA8 size
  // from its header, twice: the decoder's buffer and the scene's copy); an error refuses the
  // load with it. The service reserves these bytes against its memory budget.
  std::function<Status(std::uint64_t bytes)> reserve_decoded;
  // Checked between images and stages: when it fires, the load fails with deadline_exceeded.
  StopToken stop;
};

// Loads and validates. Errors name the problem (and the glTF path in Error::field, e.g.
// "accessors[2].sparse"); malformed input never crashes.
Result<Scene> load_gltf(const FileSet& files, const LoadOptions& options = {});

// Percent-decodes a URI reference ("Box%20With%20Spaces.png" -> "Box With Spaces.png").
// Fails on a malformed escape.
Result<std::string> percent_decode(const std::string& uri);

// The FileSet key a glTF URI names, by the URI policy alone: rejects absolute paths, "..", any
// scheme other than data: (file:, http:, https:, ...), backslashes, NUL and control characters;
// drops "." segments. data: URIs are not file names and are refused here.
Result<std::string> uri_to_key(const std::string& uri);

// One external file a glTF names: its FileSet key, the URI as written and where ("images[2].uri").
struct FileReference {
  std::string key;
  std::string uri;
  std::string field;
};

// The external files the main file's buffers and images name, in document order (a key named
// twice is listed twice), each through uri_to_key; data: URIs are checked, not listed. Reads
// nothing but `bytes` (a .gltf's JSON or a .glb), so a caller can fetch exactly these files.
Result<std::vector<FileReference>> referenced_files(const std::string& main_name,
                                                    const std::vector<std::uint8_t>& bytes);

// Resolves a glTF URI against the FileSet: rejects absolute paths, "..", any scheme other than
// data: (file:, http:, https:, ...), backslashes, NUL and control characters; returns the
// FileSet key. data: URIs are not handled here.
Result<std::string> resolve_uri(const FileSet& files, const std::string& uri);

}  // namespace terrell::scene
