// Terrell scene loader conformance tests: every .gltf/.glb of the conformance corpus (kept
// outside the repository with its own licences; README.md, "Tests"), loaded from a FileSet of
// all files in its folder. Valid models must load with the expected contents; negative ones
// must fail with an error that names the problem (or, for NoPosition, load with a warning and
// draw nothing). Skips without the corpus.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "renderer/scene/loader.h"
#include "tests/support/test_support.h"

namespace terrell::scene {
namespace {

namespace fs = std::filesystem;

struct CorpusFile {
  std::string folder;  // absolute
  std::string file;    // main file name inside the folder
};

// Readable test parameters in gtest output.
void PrintTo(const CorpusFile& c, std::ostream* os) { *os << c.file; }

std::vector<CorpusFile> corpus_files() {
  std::vector<CorpusFile> out;
  const auto dir = testing::scenes_dir();
  if (!dir) return out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(*dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const std::string ext = it->path().extension().string();
    if (ext == ".gltf" || ext == ".glb") {
      out.push_back({it->path().parent_path().string(), it->path().filename().string()});
    }
  }
  std::sort(out.begin(), out.end(),
            [](const CorpusFile& a, const CorpusFile& b) { return a.file < b.file; });
  return out;
}

// All files of the folder, keyed by their name relative to it.
FileSet folder_files(const std::string& folder) {
  FileSet files;
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    auto bytes = testing::read_file(entry.path().string());
    if (bytes) files[fs::relative(entry.path(), folder).generic_string()] = std::move(*bytes);
  }
  return files;
}

// What a file must do: load (and pass `check`), or fail with a message containing `error_has`.
struct Expectation {
  bool loads = true;
  std::vector<std::string> error_has;
  std::function<void(const Scene&)> check;
};

std::size_t decoded_images(const Scene& s) {
  return static_cast<std::size_t>(
      std::count_if(s.images.begin(), s.images.end(), [](const Image& i) {
        return i.width > 0 && i.rgba8.size() == static_cast<std::size_t>(i.width) * i.height * 4;
      }));
}

void expect_mode(const Scene& s, PrimitiveMode mode, bool indexed) {
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.meshes[0].primitives.size(), 1u);
  EXPECT_EQ(s.meshes[0].primitives[0].mode, mode);
  EXPECT_EQ(s.meshes[0].primitives[0].indices.empty(), !indexed);
  EXPECT_EQ(s.instances.size(), 1u);
}

Expectation expectation_for(const std::string& file) {
  Expectation e;
  if (file == "Box.gltf") {
    e.check = [](const Scene& s) {
      EXPECT_EQ(s.stats.meshes, 1u);
      EXPECT_EQ(s.stats.triangles, 12u);
      EXPECT_EQ(s.stats.nodes, 2u);
      EXPECT_EQ(s.materials.size(), 1u);
      EXPECT_NEAR(s.bounds.radius(), 0.5f * std::sqrt(3.0f), 1e-4f);
    };
  } else if (file == "BoxTextured.gltf") {
    e.check = [](const Scene& s) {
      EXPECT_EQ(s.stats.triangles, 12u);
      EXPECT_EQ(decoded_images(s), 1u);
      ASSERT_EQ(s.materials.size(), 1u);
      EXPECT_TRUE(s.materials[0].base_color_texture.valid());
      EXPECT_EQ(s.meshes[0].primitives[0].texcoords0.size(),
                s.meshes[0].primitives[0].positions.size());
    };
  } else if (file == "TextureCoordinateTest.glb") {
    e.check = [](const Scene& s) {
      EXPECT_GE(decoded_images(s), 1u);
      ASSERT_FALSE(s.textures.empty());
      EXPECT_GE(s.textures[0].image, 0);
    };
  } else if (file == "AlphaBlendModeTest.gltf") {
    e.check = [](const Scene& s) {
      EXPECT_EQ(decoded_images(s), s.images.size());  // JPEG and PNG
      EXPECT_GE(s.images.size(), 4u);
      bool mask = false, blend = false;
      for (const Material& m : s.materials) {
        mask |= m.alpha_mode == AlphaMode::mask;
        blend |= m.alpha_mode == AlphaMode::blend;
      }
      EXPECT_TRUE(mask);
      EXPECT_TRUE(blend);
      EXPECT_EQ(s.stats.nodes, 9u);
    };
  } else if (file == "SimpleMeshes.gltf") {
    e.check = [](const Scene& s) {
      EXPECT_EQ(s.meshes.size(), 1u);
      EXPECT_EQ(s.instances.size(), 2u);
      EXPECT_EQ(s.stats.triangles, 2u);
    };
  } else if (file == "Cameras.gltf") {
    e.check = [](const Scene& s) {
      ASSERT_EQ(s.cameras.size(), 2u);
      EXPECT_TRUE(s.cameras[0].perspective);
      EXPECT_FLOAT_EQ(s.cameras[0].yfov, 0.7f);
      EXPECT_FALSE(s.cameras[1].perspective);
      EXPECT_NEAR(s.cameras[0].position.z, 3.0f, 1e-6f);
      EXPECT_EQ(s.stats.nodes, 3u);
    };
  } else if (file == "OrientationTest.gltf") {
    e.check = [](const Scene& s) {
      EXPECT_EQ(s.stats.nodes, 13u);
      EXPECT_GT(s.instances.size(), 6u);
    };
  } else if (file == "TriangleWithoutIndices.gltf") {
    e.check = [](const Scene& s) {
      EXPECT_EQ(s.stats.triangles, 1u);
      EXPECT_TRUE(s.meshes[0].primitives[0].indices.empty());
    };
  } else if (file == "SimpleSparseAccessor.gltf") {
    e.check = [](const Scene& s) {
      // The sparse substitution lifts some vertices to y = 2 and y = 4 (accessor max).
      EXPECT_NEAR(s.bounds.max.y, 4.0f, 1e-5f);
      EXPECT_NEAR(s.bounds.max.x, 6.0f, 1e-5f);
      EXPECT_EQ(s.stats.vertices, 14u);
    };
  } else if (file == "MetalRoughSpheresNoTextures.glb") {
    e.check = [](const Scene& s) {
      EXPECT_EQ(s.stats.nodes, 119u);
      EXPECT_EQ(s.stats.meshes, 102u);
      EXPECT_EQ(s.stats.materials, 98u);
      EXPECT_GT(s.stats.triangles, 10000u);
    };
  } else if (file == "Box With Spaces.gltf") {
    e.check = [](const Scene& s) {
      EXPECT_EQ(s.images.size(), 3u);
      EXPECT_EQ(decoded_images(s), 3u);
      EXPECT_EQ(s.stats.triangles, 12u);
    };
  } else if (file.rfind("Mesh_PrimitiveMode_", 0) == 0) {
    const int n = std::stoi(file.substr(19, 2));
    // 00-06 and 07-13 (indexed): points, lines, loop, strip, triangle strip, fan, triangles;
    // 14 (UNSIGNED_BYTE) and 15 (UNSIGNED_SHORT) are indexed triangles.
    static const PrimitiveMode kModes[7] = {
        PrimitiveMode::points,     PrimitiveMode::lines,          PrimitiveMode::line_loop,
        PrimitiveMode::line_strip, PrimitiveMode::triangle_strip, PrimitiveMode::triangle_fan,
        PrimitiveMode::triangles};
    const PrimitiveMode mode = n >= 14 ? PrimitiveMode::triangles : kModes[n % 7];
    const bool indexed = n >= 7;
    e.check = [mode, indexed](const Scene& s) { expect_mode(s, mode, indexed); };
  } else if (file.rfind("Mesh_NoPosition_", 0) == 0) {
    e.check = [](const Scene& s) {
      EXPECT_TRUE(s.instances.empty());
      EXPECT_EQ(s.stats.primitives, 0u);
      EXPECT_EQ(s.stats.triangles, 0u);
      bool warned = false;
      for (const auto& w : s.warnings) warned |= w.find("POSITION") != std::string::npos;
      EXPECT_TRUE(warned);
    };
  } else if (file.rfind("Mesh_PrimitiveRestart_", 0) == 0) {
    e.loads = false;
    e.error_has = {"primitive restart value 255", "indices"};
  } else if (file == "integer-out-of-bounds.gltf") {
    e.loads = false;
    e.error_has = {"bufferViews[0].byteLength", "out of range"};
  } else if (file == "invalid-buffer-index.gltf") {
    e.loads = false;
    e.error_has = {"bufferViews[1].buffer", "buffer 1 does not exist"};
  } else if (file == "invalid-buffer-view-index.gltf" || file == "invalid-primitive-indices.gltf") {
    e.loads = false;
    e.error_has = {"bufferViews[0].buffer", "buffer 0 does not exist"};
  } else {
    e.check = [](const Scene&) {};  // a new corpus file: it must at least load
  }
  return e;
}

class SceneCorpus : public ::testing::TestWithParam<CorpusFile> {};

TEST_P(SceneCorpus, LoadsAsExpected) {
  if (!testing::scenes_dir()) GTEST_SKIP() << testing::scenes_dir_skip_message();
  const CorpusFile& c = GetParam();
  const FileSet files = folder_files(c.folder);
  LoadOptions options;
  options.main_file = c.file;
  const Result<Scene> r = load_gltf(files, options);
  const Expectation e = expectation_for(c.file);
  if (e.loads) {
    ASSERT_TRUE(r.has_value()) << c.file << ": " << r.error().message;
    EXPECT_EQ(r->stats.bytes, [&] {
      std::size_t n = 0;
      for (const auto& [name, bytes] : files) n += bytes.size();
      return n;
    }());
    e.check(*r);
  } else {
    ASSERT_FALSE(r.has_value()) << c.file << " loaded but must be rejected";
    EXPECT_EQ(r.error().code, ErrorCode::invalid_scene) << r.error().message;
    EXPECT_FALSE(r.error().field.empty()) << r.error().message;
    for (const std::string& needle : e.error_has) {
      EXPECT_NE(r.error().message.find(needle), std::string::npos)
          << "'" << needle << "' not in: " << r.error().message;
    }
  }
}

std::string corpus_name(const ::testing::TestParamInfo<CorpusFile>& info) {
  std::string name = info.param.file;
  for (char& ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return name;
}

// Without the corpus the list is empty; gtest then reports the suite as uninstantiated, which
// is allowed below, and SceneCorpusPresence skips with the message.
INSTANTIATE_TEST_SUITE_P(Scene, SceneCorpus, ::testing::ValuesIn(corpus_files()), corpus_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SceneCorpus);

TEST(SceneCorpusPresence, HasTheExpectedModels) {
  if (!testing::scenes_dir()) GTEST_SKIP() << testing::scenes_dir_skip_message();
  std::vector<std::string> names;
  for (const CorpusFile& c : corpus_files()) names.push_back(c.file);
  for (const char* required :
       {"Box.gltf", "Box With Spaces.gltf", "TextureCoordinateTest.glb", "Cameras.gltf",
        "SimpleSparseAccessor.gltf", "Mesh_PrimitiveRestart_00.gltf", "integer-out-of-bounds.gltf",
        "Mesh_NoPosition_00.gltf"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), required), names.end()) << required;
  }
}

}  // namespace
}  // namespace terrell::scene
