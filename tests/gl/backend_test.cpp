// Terrell backends: OSMesa renders the same frame as EGL (both llvmpipe here), and a bad EGL
// device index is an error that says so.
#include <gtest/gtest.h>

#include "renderer/context/context.h"
#include "renderer/pipeline/uploaded_scene.h"
#include "renderer/scene/box_room.h"
#include "service/render_job.h"
#include "tests/gl/gl_fixture.h"

namespace terrell::testing {
namespace {

Result<image::Image8> render_room(context::Backend backend) {
  context::ContextOptions o;
  o.backend = backend;
  auto ctx = context::create_context(o);
  if (!ctx) return ctx.error();
  const scene::Scene room = scene::make_box_room();
  auto gpu = pipeline::UploadedScene::upload(**ctx, room);
  if (!gpu) return gpu.error();
  auto r = pipeline::Renderer::create(**ctx);
  if (!r) return r.error();
  api::RenderRequest req;
  req.image.width = req.image.height = 128;
  req.observer.velocity = glm::dvec3(0, 0, -0.9);
  auto out = service::render_to_image(*r, *gpu, req);
  if (!out) return out.error();
  return image::decode8(out->bytes);
}

TEST(Backends, OsMesaMatchesEgl) {
  if (!context::osmesa_available_in_build())
    GTEST_SKIP() << "built without OSMesa (TERRELL_WITH_OSMESA=OFF)";
  auto egl = render_room(context::Backend::egl);
  if (!egl) GTEST_SKIP() << "no EGL context: " << egl.error().message;
  auto osmesa = render_room(context::Backend::osmesa);
  ASSERT_TRUE(osmesa) << osmesa.error().message;
  const auto cmp = image::compare(*egl, *osmesa);
  EXPECT_GE(cmp.psnr_db, 40.0);
}

TEST(Backends, BadEglDeviceIsAClearError) {
  context::ContextOptions o;
  o.egl_device = 999;
  auto ctx = context::create_context(o);
  ASSERT_FALSE(ctx);
  EXPECT_NE(ctx.error().message.find("999"), std::string::npos) << ctx.error().message;
  EXPECT_EQ(ctx.error().field, "egl_device");
}

TEST(Backends, InfoNamesTheRenderer) {
  auto ctx = context::create_context({});
  if (!ctx) GTEST_SKIP() << "no EGL context: " << ctx.error().message;
  EXPECT_FALSE((*ctx)->info().renderer.empty());
  EXPECT_NE((*ctx)->info().version.find("Compatibility"), std::string::npos)
      << (*ctx)->info().version;
}

}  // namespace
}  // namespace terrell::testing
