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

TEST(Backends, MesaVersionIsReadFromTheGlVersion) {
  EXPECT_EQ(context::mesa_version("4.5 (Compatibility Profile) Mesa 25.0.7-2~bpo12+1"),
            "25.0.7-2~bpo12+1");
  EXPECT_EQ(context::mesa_version("4.5 (Compatibility Profile) Mesa 22.3.6"), "22.3.6");
  EXPECT_EQ(context::mesa_version("3.3 (Core Profile) Mesa 23.1.0-devel (git-1234abcd)"),
            "23.1.0-devel");
  EXPECT_EQ(context::mesa_version("4.6.0 NVIDIA 550.54.14"), "");
  EXPECT_EQ(context::mesa_version(""), "");
}

TEST(Backends, InfoNamesTheMesaItLoaded) {
  auto ctx = context::create_context({});
  if (!ctx) GTEST_SKIP() << "no EGL context: " << ctx.error().message;
  const context::ContextInfo& i = (*ctx)->info();
  if (i.renderer.find("llvmpipe") == std::string::npos)
    GTEST_SKIP() << "not Mesa's llvmpipe: " << i.renderer;
  EXPECT_FALSE(i.mesa.empty()) << i.version;
  EXPECT_NE(i.version.find("Mesa " + i.mesa), std::string::npos) << i.version;
}

}  // namespace
}  // namespace terrell::testing
