// The frame plan (renderer/pipeline/frame_plan.h) without a GL context: which path a frame
// takes, its formats and face sizes, the rectangles it renders, what it keeps between frames,
// and the settings it refuses.
#include "renderer/pipeline/frame_plan.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/physics/cube.h"

namespace {

using namespace terrell;
using pipeline::FacePath;
using pipeline::FramePlanner;
using pipeline::Method;
using pipeline::RenderSettings;
using pipeline::TargetFormat;
using pipeline::View;

View forward(double beta, int size = 256) {
  View v;
  v.width = v.height = size;
  v.velocity = glm::dvec3(0.0, 0.0, -beta);  // camera looks along -Z
  return v;
}

pipeline::PlanInputs inputs() {
  pipeline::PlanInputs in;
  in.max_texture_size = 8192;
  in.bounds.empty = true;
  in.scene_background = glm::vec3(0.25f, 0.5f, 0.75f);
  return in;
}

// A scene box in front of the eye (at -Z), the eye outside it.
pipeline::PlanInputs box_ahead() {
  pipeline::PlanInputs in = inputs();
  in.bounds.empty = false;
  in.bounds.min = glm::vec3(-1.0f, -1.0f, -12.0f);
  in.bounds.max = glm::vec3(1.0f, 1.0f, -10.0f);
  in.scene_triangles = 1000;
  return in;
}

TEST(FramePlan, DefaultsTakeThePerPixelAtlasWithoutASphere) {
  FramePlanner planner;
  auto p = planner.plan(forward(0.5), RenderSettings{}, inputs());
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->path, FacePath::atlas);
  EXPECT_TRUE(p->per_pixel);
  ASSERT_NE(p->atlas, nullptr);
  EXPECT_FALSE(p->atlas->tiles.empty());
  EXPECT_EQ(p->sphere, nullptr);  // the lookup needs no sphere
  EXPECT_FALSE(p->post);          // no effects, clamp, perspective
  EXPECT_EQ(p->work_format, TargetFormat::srgb8);
  EXPECT_EQ(p->final_format, TargetFormat::srgb8);
  EXPECT_EQ(p->limit, pipeline::kMaxFaceSize);
  EXPECT_EQ(p->clear, glm::vec4(0.25f, 0.5f, 0.75f, 1.0f));  // the scene's own background
  // Looking forward, no pixel sees the face behind the eye (+Z).
  EXPECT_EQ(p->atlas->tiles_per_face[physics::kPosZ], 0);
  // The per-pixel lookup finds tiles by probe cell: they follow the magnification (adaptive).
  EXPECT_TRUE(p->atlas->adaptive);
}

TEST(FramePlan, AdaptiveTilesOnlyForThePerPixelLookup) {
  FramePlanner planner;
  RenderSettings uniform;
  uniform.atlas_split = pipeline::AtlasSplit::uniform;
  auto u = planner.plan(forward(0.9), uniform, inputs());
  ASSERT_TRUE(u) << u.error().message;
  EXPECT_TRUE(u->per_pixel);
  EXPECT_FALSE(u->atlas->adaptive);
  for (const physics::AtlasTile& t : u->atlas->tiles) EXPECT_GE(t.tiles, 1);
  // The sphere's triangles are grouped by a uniform split, whatever atlas_split says.
  RenderSettings triangles;
  triangles.atlas_lookup = pipeline::AtlasLookup::triangles;
  auto t = planner.plan(forward(0.9), triangles, inputs());
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_FALSE(t->per_pixel);
  EXPECT_FALSE(t->atlas->adaptive);
  ASSERT_NE(t->tile_ranges, nullptr);
  RenderSettings tessellated;
  tessellated.tessellation = 32;
  auto e = planner.plan(forward(0.9), tessellated, inputs());
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_FALSE(e->atlas->adaptive);
}

TEST(FramePlan, SplitChangeReplansTheAtlas) {
  FramePlanner planner;
  const View v = forward(0.99);
  RenderSettings s;
  auto a = planner.plan(v, s, inputs());
  ASSERT_TRUE(a);
  ASSERT_TRUE(a->atlas->adaptive);
  const long long adaptive_texels = a->atlas->texels();
  auto again = planner.plan(v, s, inputs());
  ASSERT_TRUE(again);
  EXPECT_EQ(again->atlas_version, a->atlas_version);  // the same plan, kept
  s.atlas_split = pipeline::AtlasSplit::uniform;
  auto u = planner.plan(v, s, inputs());
  ASSERT_TRUE(u);
  EXPECT_NE(u->atlas_version, a->atlas_version);
  EXPECT_FALSE(u->atlas->adaptive);
  // At beta 0.99 the adaptive split needs far fewer texels than the uniform one.
  EXPECT_LT(adaptive_texels, u->atlas->texels());
  s.atlas_split = pipeline::AtlasSplit::adaptive;
  auto back = planner.plan(v, s, inputs());
  ASSERT_TRUE(back);
  EXPECT_NE(back->atlas_version, u->atlas_version);
  EXPECT_TRUE(back->atlas->adaptive);
  EXPECT_EQ(back->atlas->texels(), adaptive_texels);  // the same plan as the first
}

TEST(FramePlan, UniformFacesRenderOnlyTheRectanglesOutputPixelsSample) {
  FramePlanner planner;
  RenderSettings s;
  s.face_size = 256;
  auto p = planner.plan(forward(0.0), s, inputs());
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->path, FacePath::faces);
  EXPECT_FALSE(p->per_pixel);
  for (int size : p->face_sizes) EXPECT_EQ(size, 256);
  EXPECT_EQ(p->face_edge, 256);
  // At beta 0 with a 90-degree square view the face ahead is seen whole, the one behind not at
  // all, and the side faces at most by the footprint's margin (a probe cell and a texel).
  const glm::ivec4 ahead = p->rects[physics::kNegZ];
  EXPECT_EQ(ahead, glm::ivec4(0, 0, 256, 256));
  const glm::ivec4 behind = p->rects[physics::kPosZ];
  EXPECT_TRUE(behind.z <= 0 || behind.w <= 0);
  for (int f : {physics::kPosX, physics::kNegX, physics::kPosY, physics::kNegY}) {
    const glm::ivec4 r = p->rects[static_cast<std::size_t>(f)];
    EXPECT_GT(std::max(r.z, r.w), 0) << physics::face_name(f);
    EXPECT_LE(std::min(r.z, r.w), 256 / 16) << physics::face_name(f);  // a sliver at the edge
  }
  // The sphere samples these faces, uniform (tessellation 0: adaptive per face).
  ASSERT_NE(p->sphere, nullptr);
  EXPECT_EQ(p->tile_ranges, nullptr);

  s.footprint = false;  // the paper's: every face whole
  auto whole = planner.plan(forward(0.0), s, inputs());
  ASSERT_TRUE(whole);
  for (const glm::ivec4& r : whole->rects) EXPECT_EQ(r, glm::ivec4(0, 0, 256, 256));
}

TEST(FramePlan, ExactRendersWholeFacesIntoOneCubeAndRunsTheSkyPass) {
  FramePlanner planner;
  RenderSettings s;
  s.method = Method::exact;
  auto p = planner.plan(forward(0.9), s, inputs());
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->path, FacePath::faces);
  EXPECT_TRUE(p->cube);
  EXPECT_TRUE(p->post);
  EXPECT_EQ(p->work_format, TargetFormat::rgba16f);
  EXPECT_EQ(p->sphere, nullptr);
  const int largest = *std::max_element(p->render_sizes.begin(), p->render_sizes.end());
  for (std::size_t f = 0; f < p->rects.size(); ++f) {
    EXPECT_EQ(p->face_sizes[f], largest);  // a cube map's faces are one size
    // Mipmaps average whole faces, so each is rendered whole at its own 1/D size.
    EXPECT_EQ(p->rects[f], glm::ivec4(0, 0, p->render_sizes[f], p->render_sizes[f]));
  }
  // At speed the rest-frame face ahead is minified (D > 1) and the ones behind magnified: the
  // face behind is rendered larger than the face ahead.
  EXPECT_GT(p->render_sizes[physics::kPosZ], p->render_sizes[physics::kNegZ]);
}

TEST(FramePlan, CubemapKeepsTheSphereAndItsVersion) {
  FramePlanner planner;
  RenderSettings s;
  s.method = Method::cubemap;
  auto a = planner.plan(forward(0.5), s, inputs());
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_NE(a->sphere, nullptr);
  EXPECT_TRUE(a->cube);
  EXPECT_GT(a->sphere_version, 0u);
  auto b = planner.plan(forward(0.5), s, inputs());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->sphere_version, a->sphere_version);  // same view: the same sphere, kept
  auto c = planner.plan(forward(0.6), s, inputs());
  ASSERT_TRUE(c);
  EXPECT_NE(c->sphere_version, a->sphere_version);  // a new velocity: rebuilt
  EXPECT_EQ(c->sphere->beta, glm::dvec3(0.0, 0.0, -0.6));
}

TEST(FramePlan, UniformTessellationLimitsTheAtlasTilesAndGroupsTheSphere) {
  FramePlanner planner;
  RenderSettings s;
  s.tessellation = 24;  // the largest power of two dividing 24 is 8
  auto p = planner.plan(forward(0.9), s, inputs());
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->path, FacePath::atlas);
  EXPECT_FALSE(p->per_pixel);  // an explicit tessellation draws the sphere
  ASSERT_NE(p->sphere, nullptr);
  EXPECT_EQ(p->sphere->tessellation, 24);
  ASSERT_NE(p->tile_ranges, nullptr);
  for (std::size_t f = 0; f < p->atlas->tiles_per_face.size(); ++f) {
    const int t = p->atlas->tiles_per_face[f];
    EXPECT_LE(t, 8);
    if (t > 0) {
      EXPECT_EQ(24 % t, 0);  // tiles never split a sphere cell
      EXPECT_EQ((*p->tile_ranges)[f].size(), static_cast<std::size_t>(t * t));
    }
  }
}

TEST(FramePlan, AtlasIsKeptUntilWhatItDependsOnChanges) {
  FramePlanner planner;
  const RenderSettings s;
  View v = forward(0.9);
  auto a = planner.plan(v, s, inputs());
  ASSERT_TRUE(a);
  v.position = glm::dvec3(3.0, 1.0, 2.0);  // no scene box: the plan does not see the position
  auto b = planner.plan(v, s, inputs());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->atlas_version, a->atlas_version);
  v.orientation = glm::angleAxis(0.1, glm::dvec3(0.0, 1.0, 0.0));
  auto c = planner.plan(v, s, inputs());
  ASSERT_TRUE(c);
  EXPECT_NE(c->atlas_version, a->atlas_version);
  const long long fine_texels = c->atlas->texels();  // the plan is valid until the next one
  RenderSettings coarse = s;
  coarse.face_texels_per_pixel = 0.5;
  auto d = planner.plan(v, coarse, inputs());
  ASSERT_TRUE(d);
  EXPECT_NE(d->atlas_version, c->atlas_version);
  // Half the texels per pixel: about a quarter of the texels (tiles keep a minimum size).
  EXPECT_LT(d->atlas->texels(), fine_texels / 2);
}

TEST(FramePlan, SceneFootprintShadesOnlyTheSceneRectangle) {
  FramePlanner planner;
  const RenderSettings s;
  auto empty = planner.plan(forward(0.5), s, inputs());
  ASSERT_TRUE(empty);
  ASSERT_TRUE(empty->scene_rect.has_value());
  EXPECT_TRUE(empty->scene_rect->empty());  // an empty scene: no pixel sees it

  auto p = planner.plan(forward(0.5), s, box_ahead());
  ASSERT_TRUE(p) << p.error().message;
  ASSERT_TRUE(p->atlas->scene_cap.has_value());
  ASSERT_TRUE(p->scene_rect.has_value());
  const physics::PixelRect r = *p->scene_rect;
  EXPECT_FALSE(r.empty());
  // A 2 m box 10 m ahead, seen at 90 degrees: well inside the image, around its centre.
  EXPECT_GT(r.x0, 0);
  EXPECT_LT(r.x1, 256);
  EXPECT_LT(r.x0, 128);
  EXPECT_GT(r.x1, 128);
  EXPECT_LT(r.area(), 256LL * 256 / 4);

  RenderSettings off = s;
  off.scene_footprint = false;
  auto all = planner.plan(forward(0.5), off, box_ahead());
  ASSERT_TRUE(all);
  EXPECT_FALSE(all->scene_rect.has_value());  // every pixel looked up
  EXPECT_FALSE(all->atlas->scene_cap.has_value());
  EXPECT_GE(all->atlas->tiles.size(), p->atlas->tiles.size());
}

TEST(FramePlan, SceneCapDropsAdaptiveAndUniformTilesAlike) {
  // Flying at a box ahead: with either split the cap drops tiles, and the tiles kept are those
  // of the plan without the cap.
  for (const pipeline::AtlasSplit split :
       {pipeline::AtlasSplit::adaptive, pipeline::AtlasSplit::uniform}) {
    FramePlanner planner;
    RenderSettings s;
    s.atlas_split = split;
    auto p = planner.plan(forward(0.9), s, box_ahead());
    ASSERT_TRUE(p) << p.error().message;
    EXPECT_EQ(p->atlas->adaptive, split == pipeline::AtlasSplit::adaptive);
    ASSERT_TRUE(p->atlas->scene_cap.has_value());
    // (The plan is the planner's until its next plan: what is compared is copied.)
    const int dropped = p->atlas->tiles_dropped;
    EXPECT_GT(dropped, 0);
    const std::vector<physics::AtlasTile> kept = p->atlas->tiles;
    const long long kept_texels = p->atlas->texels();
    s.scene_footprint = false;
    auto all = planner.plan(forward(0.9), s, box_ahead());
    ASSERT_TRUE(all) << all.error().message;
    EXPECT_EQ(all->atlas->adaptive, split == pipeline::AtlasSplit::adaptive);
    EXPECT_EQ(kept.size() + static_cast<std::size_t>(dropped), all->atlas->tiles.size());
    EXPECT_LT(kept_texels, all->atlas->texels());
    for (const physics::AtlasTile& t : kept) {
      EXPECT_TRUE(std::any_of(
          all->atlas->tiles.begin(), all->atlas->tiles.end(), [&](const physics::AtlasTile& w) {
            return w.face == t.face && w.c0 == t.c0 && w.c1 == t.c1 && w.r0 == t.r0 &&
                   w.r1 == t.r1 && w.width == t.width && w.height == t.height;
          }));
    }
  }
}

TEST(FramePlan, PanoramasGoThroughTheObserverCube) {
  FramePlanner planner;
  View v = forward(0.5);
  v.projection = physics::Projection::equirect;
  v.width = 512;
  v.height = 256;
  auto p = planner.plan(v, RenderSettings{}, inputs());
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->path, FacePath::faces);  // the atlas is for perspective output only
  EXPECT_TRUE(p->post);
  EXPECT_EQ(p->work_format, TargetFormat::rgba16f);
  // Two observer-cube texels per output pixel's angle: 512 pixels over 2 pi radians.
  const int expected = static_cast<int>(std::ceil(2.0 * 512.0 / (2.0 * std::numbers::pi)));
  EXPECT_EQ(p->observer_cube_size, expected);
  for (const glm::ivec4& r : p->rects) EXPECT_GT(r.z, 0);  // a panorama sees every face
}

TEST(FramePlan, FormatsFollowTheOutputAndTheEffects) {
  FramePlanner planner;
  RenderSettings s;
  s.linear_float = true;
  auto f = planner.plan(forward(0.5), s, inputs());
  ASSERT_TRUE(f);
  EXPECT_EQ(f->work_format, TargetFormat::rgba16f);
  EXPECT_EQ(f->final_format, TargetFormat::rgba32f);
  EXPECT_FALSE(f->post);

  RenderSettings fx;
  fx.effects.doppler = true;
  auto d = planner.plan(forward(0.5), fx, inputs());
  ASSERT_TRUE(d);
  EXPECT_TRUE(d->post);
  EXPECT_EQ(d->work_format, TargetFormat::rgba16f);
  EXPECT_EQ(d->final_format, TargetFormat::srgb8);

  RenderSettings tone;
  tone.tonemap = pipeline::Tonemap::aces;
  auto t = planner.plan(forward(0.5), tone, inputs());
  ASSERT_TRUE(t);
  EXPECT_TRUE(t->post);
}

TEST(FramePlan, BackgroundsOtherThanAColourUseFaceTextures) {
  FramePlanner planner;
  RenderSettings s;
  s.background.kind = pipeline::Background::Kind::stars;
  auto p = planner.plan(forward(0.5), s, inputs());
  ASSERT_TRUE(p);
  EXPECT_EQ(p->path, FacePath::faces);
  s.background.kind = pipeline::Background::Kind::color;
  s.background.color = glm::vec3(0.1f, 0.2f, 0.3f);
  auto c = planner.plan(forward(0.5), s, inputs());
  ASSERT_TRUE(c);
  EXPECT_EQ(c->path, FacePath::atlas);
  EXPECT_EQ(c->clear, glm::vec4(0.1f, 0.2f, 0.3f, 1.0f));
}

TEST(FramePlan, PlainAndPolygonRenderNoFaces) {
  FramePlanner planner;
  for (Method m : {Method::plain, Method::polygon}) {
    RenderSettings s;
    s.method = m;
    auto p = planner.plan(forward(0.5), s, inputs());
    ASSERT_TRUE(p);
    EXPECT_EQ(p->path, FacePath::none);
    EXPECT_EQ(p->sphere, nullptr);
  }
}

TEST(FramePlan, TheTextureLimitCapsTheFaces) {
  FramePlanner planner;
  pipeline::PlanInputs in = inputs();
  in.max_texture_size = 1024;
  RenderSettings s;
  s.face_size = 2048;
  auto p = planner.plan(forward(0.5), s, in);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().field, "render.face_size");
  EXPECT_NE(p.error().message.find("[1, 1024]"), std::string::npos) << p.error().message;
  s.face_size = 0;
  auto q = planner.plan(forward(0.99, 1024), s, in);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->limit, 1024);
  EXPECT_LE(std::max(q->atlas->width, q->atlas->height), 1024);
}

TEST(FramePlan, RefusesSettingsOutOfRangeNamingTheField) {
  struct Case {
    void (*set)(RenderSettings&);
    const char* field;
  };
  const Case cases[] = {
      {[](RenderSettings& s) { s.exposure_ev = pipeline::kMaxExposureEv + 1.0; }, "image.exposure"},
      {[](RenderSettings& s) { s.exposure_ev = std::nan(""); }, "image.exposure"},
      {[](RenderSettings& s) { s.illuminant_k = pipeline::kMinIlluminantK - 1.0; },
       "render.illuminant_k"},
      {[](RenderSettings& s) { s.illuminant_k = pipeline::kMaxIlluminantK + 1.0; },
       "render.illuminant_k"},
      {[](RenderSettings& s) { s.polygon_subdivision = pipeline::kMaxPolygonSubdivision + 1; },
       "render.polygon_subdivision"},
      {[](RenderSettings& s) { s.face_texels_per_pixel = 0.0; }, "render.face_texels_per_pixel"},
      {[](RenderSettings& s) { s.face_texels_per_pixel = pipeline::kMaxFaceTexelsPerPixel * 2; },
       "render.face_texels_per_pixel"},
      {[](RenderSettings& s) { s.face_size = -1; }, "render.face_size"},
  };
  for (const Case& c : cases) {
    RenderSettings s;
    c.set(s);
    FramePlanner planner;
    auto p = planner.plan(forward(0.5), s, inputs());
    ASSERT_FALSE(p) << c.field;
    EXPECT_EQ(p.error().code, ErrorCode::invalid_argument);
    EXPECT_EQ(p.error().field, c.field);
  }
  // The limits themselves are accepted.
  RenderSettings edge;
  edge.exposure_ev = -pipeline::kMaxExposureEv;
  edge.illuminant_k = pipeline::kMaxIlluminantK;
  edge.face_texels_per_pixel = pipeline::kMaxFaceTexelsPerPixel;
  FramePlanner planner;
  EXPECT_TRUE(planner.plan(forward(0.5, 64), edge, inputs()));
}

TEST(FramePlan, MethodNamesComeFromOneTable) {
  for (const auto& e : pipeline::kMethodNames) {
    auto m = pipeline::parse_method(e.name);
    ASSERT_TRUE(m);
    EXPECT_EQ(*m, e.value);
    EXPECT_STREQ(pipeline::to_string(e.value), e.name);
  }
  auto bad = pipeline::parse_method("spherical");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message,
            "method must be 'sphere', 'cubemap', 'exact', 'polygon' or 'plain' (got 'spherical')");
  EXPECT_EQ(bad.error().field, "render.method");
  EXPECT_STREQ(pipeline::to_string(pipeline::Tonemap::none), "none");
  EXPECT_FALSE(pipeline::parse_tonemap("none"));  // not a name users give
}

}  // namespace
