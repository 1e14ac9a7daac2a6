// Terrell pipeline: the frame plan. Everything a frame decides before it touches GL, as plain
// data: the settings checked, the path (the face atlas, a texture per face, or the scene drawn
// directly), the formats of the render targets, each face's size and the rectangle of it that
// output pixels sample, the atlas's tiles, the aberrated sphere, the per-pixel lookup's scene
// rectangle, and which of the cached results had to be rebuilt for this frame. GL-free: the unit
// tests check plans without a context; renderer.cpp executes them pass by pass.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/core/result.h"
#include "renderer/physics/cube.h"
#include "renderer/physics/direction_cap.h"
#include "renderer/physics/face_atlas.h"
#include "renderer/physics/projection.h"
#include "renderer/physics/sphere_mesh.h"
#include "renderer/pipeline/frame.h"
#include "renderer/pipeline/memo.h"
#include "renderer/scene/scene.h"

namespace terrell::pipeline {

// The pixel formats of render targets, named without GL: 8-bit sRGB, linear half float and
// linear float.
enum class TargetFormat { srgb8, rgba16f, rgba32f };

// How the rest-frame sky is made: `atlas`, the seen tiles of every face packed into one
// texture; `faces`, a texture per face (or the rest cube map); `none`, no rest-frame faces
// (methods plain and polygon draw the scene directly).
enum class FacePath { none, atlas, faces };

// What the plan needs to know of the scene and the context.
struct PlanInputs {
  int max_texture_size = 0;  // GL_MAX_TEXTURE_SIZE; 0 = unknown (kMaxFaceSize)
  scene::Bounds bounds;      // the scene's, world space
  long long scene_triangles = 0;
  glm::vec3 scene_background{0.0f};  // the scene's own background colour, linear RGB
};

struct FramePlan {
  Method method = Method::sphere;
  bool float_out = false;  // linear float output (EXR)
  bool panorama = false;   // equirect or fisheye output (through the observer cube)
  bool post = false;       // the sky pass runs: effects, tone mapping, panoramas, method exact
  bool cube = false;       // the rest-frame faces form one cube map (cubemap, exact)
  TargetFormat work_format = TargetFormat::srgb8;   // the faces and the observer's picture
  TargetFormat final_format = TargetFormat::srgb8;  // what is read back
  int limit = kMaxFaceSize;                         // the largest texture edge the frame may use
  glm::vec4 clear{0.0f, 0.0f, 0.0f, 1.0f};  // the background colour the faces are cleared to
  physics::SkyView sky_view;                // the output image's view of the sky
  physics::PerspectiveView pv;              // the same as a perspective camera

  FacePath path = FacePath::none;
  // Path faces: each face texture's edge (a cube's are all the largest), the edge each face is
  // rendered at (below the cube's size, magnified into it by a blit), and the rectangle of
  // each rendered face that output pixels sample (x, y, width, height; empty: not rendered).
  std::array<int, physics::kFaceCount> face_sizes{};
  std::array<int, physics::kFaceCount> render_sizes{};
  std::array<glm::ivec4, physics::kFaceCount> rects{};
  int face_edge = 0;  // the largest face's edge
  // Path atlas: the tile plan (owned by the planner, valid until its next plan) and its
  // version (a new number whenever the planner made a new plan). Its tiles are adaptive for
  // the per-pixel lookup (RenderSettings::atlas_split), else uniform T x T.
  const physics::FaceAtlas* atlas = nullptr;
  std::uint64_t atlas_version = 0;
  // Path atlas, looked up per pixel, with RenderSettings::sky_reuse: the atlas's tiles are the
  // sky grid's (physics::plan_sky_atlas), not yet placed; the renderer's sky cache places them.
  bool sky = false;
  // Path atlas looked up per output pixel (AtlasLookup::per_pixel with the adaptive sphere);
  // else the sphere's triangles sample the faces.
  bool per_pixel = false;
  // The per-pixel lookup's pixels that can see the scene (RenderSettings::scene_footprint):
  // nullopt, every pixel; an empty rectangle, none (an empty scene).
  std::optional<physics::PixelRect> scene_rect;

  // Methods sphere and cubemap without the per-pixel lookup: the aberrated sphere (owned by the
  // planner) and, for the atlas, its triangles grouped by tile; `sphere_version` is a new
  // number whenever the sphere's vertices or index order change (upload them again).
  const physics::SphereMesh* sphere = nullptr;
  const std::array<std::vector<physics::IndexRange>, physics::kFaceCount>* tile_ranges = nullptr;
  std::uint64_t sphere_version = 0;
  double sphere_build_ms = 0.0;  // time this plan spent building and grouping the sphere

  // Panoramas: the observer cube's edge (the sky drawn by the method into six 90-degree
  // views, then resampled into the projection).
  int observer_cube_size = 0;
};

// The views two frames share when they share everything the face plans depend on: all of a
// View but its position.
struct PlanView {
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};
  glm::dvec3 velocity{0.0};
  double fov_y = 0.0;
  int width = 0, height = 0;
  physics::Projection projection = physics::Projection::perspective;
  bool operator==(const PlanView&) const = default;
};
PlanView plan_view(const View& view);

// Plans frames, keeping the costly parts (face sizes, footprints, the atlas's probes and
// tiles, the sphere and its grouping) for the next frame that asks for the same.
class FramePlanner {
 public:
  // Checks the settings (invalid_argument naming the field) and plans the frame.
  Result<FramePlan> plan(const View& view, const RenderSettings& settings,
                         const PlanInputs& inputs);
  // The sphere of the last plan that had one (tests, the interpolation-error report).
  const physics::SphereMesh& sphere() const { return sphere_.value(); }

 private:
  Status plan_faces(const View& view, const RenderSettings& settings, FramePlan& plan);
  void plan_atlas(const View& view, const RenderSettings& settings, const PlanInputs& inputs,
                  FramePlan& plan);
  void plan_sphere(const View& view, const RenderSettings& settings, FramePlan& plan);

  struct SizesKey {
    PlanView view;
    double texels_per_pixel = 0.0;
    int limit = 0;
    bool operator==(const SizesKey&) const = default;
  };
  struct AtlasKey {
    PlanView view;
    physics::FaceAtlasOptions options;
    bool sky = false;
    bool operator==(const AtlasKey&) const = default;
  };
  struct SphereKey {
    bool adaptive = false;
    PlanView view;  // adaptive: the whole view; uniform: the velocity alone
    int tessellation = 0;
    bool operator==(const SphereKey&) const = default;
  };
  using TileCounts = std::array<int, physics::kFaceCount>;
  using TileRanges = std::array<std::vector<physics::IndexRange>, physics::kFaceCount>;

  Memo<SizesKey, std::array<int, physics::kFaceCount>> sizes_;
  Memo<PlanView, std::array<physics::FaceFootprint, physics::kFaceCount>> footprints_;
  Memo<PlanView, physics::FaceAtlasProbes> probes_;
  Memo<AtlasKey, physics::FaceAtlas> atlas_;
  Memo<SphereKey, physics::SphereMesh> sphere_;
  Memo<TileCounts, TileRanges> grouping_;
  std::uint64_t atlas_version_ = 0;
  std::uint64_t sphere_version_ = 0;
};

}  // namespace terrell::pipeline
