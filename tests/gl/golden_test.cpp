// Terrell golden images: the box room and two conformance scenes at beta = 0, 0.5, 0.9, 0.99,
// compared with tests/golden/*.png (per-pixel tolerance 5/255 on all but 0.1% of pixels, PSNR
// >= 40 dB). A failing test writes <name>.actual.png and <name>.diff.png to the test output
// folder. The goldens are fresh frames (render.sky_reuse off): a frame through the sky cache
// samples other texels (whole grid tiles, up to twice finer) and is held to the exact reference
// instead (tests/gl/sky_reuse_test.cpp). TERRELL_UPDATE_GOLDENS=1 (scripts/update-goldens.sh)
// writes the goldens instead: look at them before committing.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "renderer/pipeline/uploaded_scene.h"
#include "renderer/scene/box_room.h"
#include "renderer/scene/loader.h"
#include "service/render_job.h"
#include "tests/gl/gl_fixture.h"
#include "tests/support/test_support.h"

namespace terrell::testing {
namespace {

bool updating() {
  const char* v = std::getenv("TERRELL_UPDATE_GOLDENS");
  return v != nullptr && std::string(v) == "1";
}

class GoldenTest : public GlTest {
 public:
  void check(const scene::Scene& s, const api::RenderRequest& req, const std::string& name) {
    SCOPED_TRACE(name);
    auto gpu = pipeline::UploadedScene::upload(*ctx_, s);
    ASSERT_TRUE(gpu) << gpu.error().message;
    api::RenderRequest fresh = req;
    fresh.render.sky_reuse = false;
    auto out = service::render_to_image(*renderer_, *gpu, fresh);
    ASSERT_TRUE(out) << out.error().message;
    const std::string golden = golden_dir() + "/" + name + ".png";
    if (updating()) {
      ASSERT_TRUE(image::write_file(golden, out->bytes));
      return;
    }
    auto actual = image::decode8(out->bytes);
    ASSERT_TRUE(actual);
    const auto st = image::check_golden(*actual, golden, output_dir() + "/" + name);
    EXPECT_TRUE(st) << st.error().message;
  }
};

struct Speed {
  double beta;
  const char* tag;
};
const Speed kSpeeds[] = {{0.0, "0"}, {0.5, "0_5"}, {0.9, "0_9"}, {0.99, "0_99"}};

TEST_F(GoldenTest, BoxRoom) {
  const scene::Scene room = scene::make_box_room();
  for (const Speed& sp : kSpeeds) {
    api::RenderRequest req;
    req.image.width = req.image.height = 256;
    req.observer.velocity = glm::dvec3(0, 0, -sp.beta);
    check(room, req, std::string("box_room_beta_") + sp.tag);
  }
}

scene::FileSet folder(const std::string& dir) {
  scene::FileSet files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    if (auto bytes = read_file(e.path().string()))
      files[e.path().filename().string()] = std::move(*bytes);
  }
  return files;
}

// Conformance scenes (third-party, found through TERRELL_SCENES_DIR): framed by the default
// pose and moving toward the scene's centre.
class CorpusGoldenTest : public GoldenTest {
 public:
  void run(const std::string& folder_name, const std::string& file, const std::string& golden) {
    const auto dir = scenes_dir();
    if (!dir) GTEST_SKIP() << scenes_dir_skip_message();
    scene::LoadOptions lo;
    lo.main_file = file;
    auto s = scene::load_gltf(folder(*dir + "/" + folder_name), lo);
    ASSERT_TRUE(s) << s.error().message;
    // The default pose stands at centre + d * normalize(0, 0.35, 1): move toward the centre.
    const glm::dvec3 toward = -glm::normalize(glm::dvec3(0.0, 0.35, 1.0));
    for (const Speed& sp : kSpeeds) {
      api::RenderRequest req;
      req.image.width = req.image.height = 256;
      req.observer.velocity = sp.beta * toward;
      check(*s, req, golden + "_beta_" + sp.tag);
    }
  }
};

TEST_F(CorpusGoldenTest, OrientationTest) {
  run("OrientationTest", "OrientationTest.gltf", "orientation_test");
}
TEST_F(CorpusGoldenTest, MetalRoughSpheres) {
  run("MetalRoughSpheresNoTextures", "MetalRoughSpheresNoTextures.glb", "metal_rough_spheres");
}

}  // namespace
}  // namespace terrell::testing
