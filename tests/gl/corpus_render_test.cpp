// Terrell conformance: every scene in the shared corpus either loads and renders (method
// sphere at beta = 0.5, and plain) without an error, or is rejected by the loader with a
// message; nothing crashes. Skips with the reason when the corpus is absent.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/pipeline/uploaded_scene.h"
#include "renderer/scene/loader.h"
#include "service/render_job.h"
#include "tests/gl/gl_fixture.h"
#include "tests/support/test_support.h"

namespace terrell::testing {
namespace {

namespace fs = std::filesystem;

class CorpusRenderTest : public GlTest {};

TEST_F(CorpusRenderTest, EverySceneRendersOrIsRejected) {
  const auto dir = scenes_dir();
  if (!dir) GTEST_SKIP() << scenes_dir_skip_message();
  int rendered = 0, rejected = 0;
  for (const auto& entry : fs::recursive_directory_iterator(*dir)) {
    const std::string ext = entry.path().extension().string();
    if (!entry.is_regular_file() || (ext != ".gltf" && ext != ".glb")) continue;
    SCOPED_TRACE(entry.path().string());
    scene::FileSet files;
    for (const auto& f : fs::directory_iterator(entry.path().parent_path())) {
      if (f.is_regular_file()) files[f.path().filename().string()] = *read_file(f.path().string());
    }
    scene::LoadOptions lo;
    lo.main_file = entry.path().filename().string();
    auto s = scene::load_gltf(files, lo);
    if (!s) {
      EXPECT_FALSE(s.error().message.empty());
      ++rejected;
      continue;
    }
    auto gpu = pipeline::UploadedScene::upload(*ctx_, *s);
    ASSERT_TRUE(gpu) << gpu.error().message;
    for (const auto method : {pipeline::Method::sphere, pipeline::Method::plain}) {
      api::RenderRequest req;
      req.image.width = req.image.height = 96;
      req.observer.velocity = glm::dvec3(0.0, 0.0, -0.5);
      req.render.method = method;
      auto out = service::render_to_image(*renderer_, *gpu, req);
      ASSERT_TRUE(out) << out.error().message;
      EXPECT_GT(out->bytes.size(), 100u);
    }
    ++rendered;
  }
  std::printf("[ corpus ] %d rendered, %d rejected\n", rendered, rejected);
  EXPECT_GT(rendered, 20);
  EXPECT_GT(rejected, 5);
}

}  // namespace
}  // namespace terrell::testing
