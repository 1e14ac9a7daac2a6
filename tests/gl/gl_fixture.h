// Terrell GL tests: a fixture with a real headless context. Without one the tests skip and
// say why, unless TERRELL_REQUIRE_GL=1 (set by .ci/run), where a missing context fails.
#pragma once

#include <cstdlib>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "renderer/context/context.h"
#include "renderer/image/image.h"
#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/renderer.h"

namespace terrell::testing {

class GlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto ctx = context::create_context(options());
    if (!ctx) {
      const char* req = std::getenv("TERRELL_REQUIRE_GL");
      if (req != nullptr && std::string(req) == "1") {
        FAIL() << "no headless GL context: " << ctx.error().message;
      }
      GTEST_SKIP() << "no headless GL context could be made: " << ctx.error().message;
    }
    ctx_ = std::move(*ctx);
    auto r = pipeline::Renderer::create(*ctx_);
    ASSERT_TRUE(r) << r.error().message;
    renderer_ = std::make_unique<pipeline::Renderer>(std::move(*r));
  }
  void TearDown() override {
    renderer_.reset();
    ctx_.reset();
  }
  virtual context::ContextOptions options() const { return {}; }

  const gl::Api& gl() const { return ctx_->gl(); }

  // Uploads `s` and renders one frame of it.
  Result<pipeline::Frame> render(const scene::Scene& s, const pipeline::View& v,
                                 const pipeline::RenderSettings& settings = {}) {
    auto gpu = pipeline::upload_scene(gl(), s);
    if (!gpu) return gpu.error();
    return renderer_->render(*gpu, v, settings);
  }

  std::unique_ptr<context::Context> ctx_;
  std::unique_ptr<pipeline::Renderer> renderer_;
};

// Writes an image for a person to look at (and for CI artefacts) under the test output dir.
void save_for_review(const image::Image8& img, const std::string& name);

}  // namespace terrell::testing
