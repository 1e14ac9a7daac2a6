// Terrell pipeline: the frame plan (see frame_plan.h).
#include "renderer/pipeline/frame_plan.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "renderer/core/clock.h"
#include "renderer/physics/sky_tiles.h"

namespace terrell::pipeline {

namespace {

// The sky grid's probes: every second corner (its tiles span 4 x 4 probe cells).
constexpr int kSkyProbeStride = 2;

bool needs_rest_faces(Method m) {
  return m == Method::sphere || m == Method::cubemap || m == Method::exact;
}

// A face footprint (u, v box) as a texel rectangle (x, y, width, height) of a size^2 face,
// grown by one probe cell and one texel (bilinear filtering) on every side.
glm::ivec4 footprint_rect(const physics::FaceFootprint& fp, int size) {
  const double pad = physics::kFootprintProbeCell;
  auto lo = [&](double u) {
    return std::clamp(static_cast<int>(std::floor((u - pad) * size)) - 1, 0, size);
  };
  auto hi = [&](double u) {
    return std::clamp(static_cast<int>(std::ceil((u + pad) * size)) + 1, 0, size);
  };
  const int x0 = lo(fp.u0), y0 = lo(fp.v0), x1 = hi(fp.u1), y1 = hi(fp.v1);
  return glm::ivec4(x0, y0, x1 - x0, y1 - y0);
}

Status check_settings(const RenderSettings& settings) {
  if (!std::isfinite(settings.exposure_ev) || std::abs(settings.exposure_ev) > kMaxExposureEv) {
    return make_error(
        ErrorCode::invalid_argument,
        "exposure must be a finite EV in " + range_text(-kMaxExposureEv, kMaxExposureEv),
        "image.exposure");
  }
  if (!(settings.illuminant_k >= kMinIlluminantK && settings.illuminant_k <= kMaxIlluminantK)) {
    return make_error(
        ErrorCode::invalid_argument,
        "illuminant_k must be in " + range_text(kMinIlluminantK, kMaxIlluminantK) + " K",
        "render.illuminant_k");
  }
  if (settings.polygon_subdivision < 0 || settings.polygon_subdivision > kMaxPolygonSubdivision) {
    return make_error(ErrorCode::invalid_argument,
                      "polygon_subdivision must be in " + range_text(0, kMaxPolygonSubdivision),
                      "render.polygon_subdivision");
  }
  if (needs_rest_faces(settings.method) && settings.face_size == 0 &&
      !(settings.face_texels_per_pixel > 0.0 &&
        settings.face_texels_per_pixel <= kMaxFaceTexelsPerPixel)) {
    return make_error(ErrorCode::invalid_argument,
                      "face_texels_per_pixel must be in (0, " +
                          std::to_string(static_cast<int>(kMaxFaceTexelsPerPixel)) + "]",
                      "render.face_texels_per_pixel");
  }
  return {};
}

}  // namespace

PlanView plan_view(const View& view) {
  return PlanView{view.orientation, view.velocity, view.fov_y,
                  view.width,       view.height,   view.projection};
}

Result<FramePlan> FramePlanner::plan(const View& view, const RenderSettings& settings,
                                     const PlanInputs& inputs) {
  if (auto st = check_settings(settings); !st) return st.error();
  FramePlan p;
  const Method method = settings.method;
  p.method = method;
  p.float_out = settings.linear_float;
  p.panorama = view.projection != physics::Projection::perspective;
  const bool effects = settings.effects.doppler || settings.effects.searchlight;
  const bool tone =
      !p.float_out && (settings.tonemap != Tonemap::clamp || settings.exposure_ev != 0.0);
  // The sky pass runs for effects, tone mapping, panoramas and method exact; everything before
  // it is then linear half float.
  p.post = effects || tone || p.panorama || method == Method::exact;
  p.work_format = (p.post || p.float_out) ? TargetFormat::rgba16f : TargetFormat::srgb8;
  p.final_format = p.float_out ? TargetFormat::rgba32f : TargetFormat::srgb8;
  // The clear colour: the background colour, else the scene's own.
  const Background::Kind bg_kind = settings.background.kind;
  p.clear = glm::vec4(
      bg_kind == Background::Kind::color ? settings.background.color : inputs.scene_background,
      1.0f);
  p.sky_view.projection = view.projection;
  p.sky_view.orientation = view.orientation;
  p.sky_view.fov_y = view.fov_y;
  p.sky_view.width = view.width;
  p.sky_view.height = view.height;
  p.pv = physics::as_perspective(p.sky_view);
  p.limit =
      std::min(kMaxFaceSize, inputs.max_texture_size > 0 ? inputs.max_texture_size : kMaxFaceSize);
  p.cube = method == Method::cubemap || method == Method::exact;

  const bool use_atlas = method == Method::sphere && !p.panorama && settings.face_size == 0 &&
                         settings.footprint && settings.layout == FaceLayout::atlas &&
                         (bg_kind == Background::Kind::scene || bg_kind == Background::Kind::color);
  // The atlas looked up per pixel (else the sphere's triangles sample it).
  p.per_pixel =
      use_atlas && settings.atlas_lookup == AtlasLookup::per_pixel && settings.tessellation == 0;
  if (use_atlas) {
    p.path = FacePath::atlas;
    p.sky = p.per_pixel && settings.sky_reuse;
    plan_atlas(view, settings, inputs, p);
  } else if (needs_rest_faces(method)) {
    p.path = FacePath::faces;
    if (auto st = plan_faces(view, settings, p); !st) return st.error();
  }
  if ((method == Method::sphere || method == Method::cubemap) && !p.per_pixel) {
    plan_sphere(view, settings, p);
  }
  // Where the per-pixel lookup can see the scene (RenderSettings::scene_footprint): nullopt,
  // everywhere; else the pixels of the plan's lookup cap, aberrated (none for an empty scene).
  if (p.per_pixel && settings.scene_footprint) {
    if (inputs.bounds.empty) {
      p.scene_rect = physics::PixelRect{};
    } else if (p.atlas->scene_cap) {
      p.scene_rect = physics::cap_pixel_rect(
          p.pv, physics::aberrate_cap_to_observer(*p.atlas->scene_cap, view.velocity));
    }
  }
  if (p.panorama) {
    p.observer_cube_size =
        std::clamp(static_cast<int>(std::ceil(2.0 * physics::sky_pixels_per_radian(p.sky_view))),
                   64, std::min(p.limit, 2048));
  }
  return p;
}

// Layout atlas: the tiles for this view (with the scene's cap of rest directions when the
// lookup is per pixel and the scene is seen from outside its box, dropping the tiles no pixel
// sees the scene through).
void FramePlanner::plan_atlas(const View& view, const RenderSettings& settings,
                              const PlanInputs& inputs, FramePlan& p) {
  physics::FaceAtlasOptions o;
  o.texels_per_pixel = settings.face_texels_per_pixel;
  o.max_size = p.limit;
  o.tile_cost_texels = kAtlasTileCostTexels +
                       kAtlasTileCostPerTriangle * static_cast<double>(inputs.scene_triangles);
  // Tiles must not split a sphere cell: at most the largest power of two dividing the cells.
  o.max_tiles = settings.tessellation > 0 ? std::min(physics::kMaxAtlasTiles,
                                                     settings.tessellation & -settings.tessellation)
                                          : physics::kMaxAtlasTiles;
  // The per-pixel lookup finds tiles by probe cell, so its tiles may follow the magnification
  // (adaptive); the sphere's triangles are grouped by a uniform T x T split.
  o.adaptive = p.per_pixel && settings.atlas_split == AtlasSplit::adaptive;
  if (p.sky) o.gutter = physics::kSkyGutter;
  // RenderSettings::scene_footprint: the rest directions the scene's box lies in, from outside
  // it (none from inside: it is seen all around); widened by FaceAtlasOptions::scene_margin_texels.
  const scene::Bounds& bounds = inputs.bounds;
  if (p.per_pixel && settings.scene_footprint && !bounds.empty) {
    o.scene_cap =
        physics::box_direction_cap(view.position, glm::dvec3(bounds.min), glm::dvec3(bounds.max));
  }
  const PlanView pv = plan_view(view);
  bool made = false;
  const physics::FaceAtlas& atlas = atlas_.get(
      AtlasKey{pv, o, p.sky},
      [&] {
        if (p.sky) {
          return physics::plan_sky_atlas(
              physics::probe_face_atlas(view.velocity, p.pv, o.margin_px, kSkyProbeStride), o);
        }
        const physics::FaceAtlasProbes& probes = probes_.get(
            pv, [&] { return physics::probe_face_atlas(view.velocity, p.pv, o.margin_px); });
        return physics::plan_face_atlas(probes, o);
      },
      &made);
  if (made) ++atlas_version_;
  p.atlas = &atlas;
  p.atlas_version = atlas_version_;
}

// Path faces: uniform faces (the paper's) when a size is given, else each face's size from the
// 1/D rule for this view (physics::plan_face_sizes); and the rectangle of each face that
// output pixels sample.
Status FramePlanner::plan_faces(const View& view, const RenderSettings& settings, FramePlan& p) {
  if (settings.face_size < 0 || settings.face_size > p.limit) {
    return make_error(ErrorCode::invalid_argument,
                      "face_size must be in [1, " + std::to_string(p.limit) + "] (got " +
                          std::to_string(settings.face_size) + ")",
                      "render.face_size");
  }
  std::array<int, physics::kFaceCount> sizes{};
  if (settings.face_size > 0) {
    sizes.fill(settings.face_size);
  } else {
    const double tpp = settings.face_texels_per_pixel;
    sizes = sizes_.get(SizesKey{plan_view(view), tpp, p.limit}, [&] {
      return p.panorama ? physics::plan_sky_face_sizes(view.velocity,
                                                       physics::sky_pixels_per_radian(p.sky_view),
                                                       tpp, 32, std::min(p.limit, 2048))
                        : physics::plan_face_sizes(view.velocity, p.pv, tpp, 32, p.limit);
    });
  }
  const int face = *std::max_element(sizes.begin(), sizes.end());
  // A cube map's faces are all one size, the largest face's, which at high speed is several
  // times the others (the magnified rear of the sky at the image's edges). Each face is still
  // rendered at its own 1/D size and magnified into the cube face by a linear blit (no texel
  // the rule does not ask for is shaded).
  p.render_sizes = sizes;
  if (p.cube) sizes.fill(face);
  p.face_edge = face;
  p.face_sizes = sizes;
  // Which texels of each face some output pixel samples (cached with the view). Panoramas see
  // every face whole; the exact method's mipmaps average whole faces, so it renders whole faces
  // too (a stale texel would leak into the coarse levels).
  if (settings.footprint && !p.panorama && p.method != Method::exact) {
    const auto& footprints = footprints_.get(
        plan_view(view), [&] { return physics::plan_face_footprints(view.velocity, p.pv); });
    for (std::size_t f = 0; f < p.rects.size(); ++f) {
      p.rects[f] =
          footprints[f].seen ? footprint_rect(footprints[f], p.render_sizes[f]) : glm::ivec4(0);
    }
  } else {
    for (std::size_t f = 0; f < p.rects.size(); ++f) {
      p.rects[f] = glm::ivec4(0, 0, p.render_sizes[f], p.render_sizes[f]);
    }
  }
  return {};
}

// The sphere's texture coordinates (methods sphere, cubemap), cached per velocity and
// tessellation: uniform (the paper's) when a tessellation is given, adaptive per face otherwise,
// which depends on the view too (panoramas: the six observer-cube views).
void FramePlanner::plan_sphere(const View& view, const RenderSettings& settings, FramePlan& p) {
  const auto t0 = Clock::now();
  const bool adaptive = settings.tessellation <= 0;
  SphereKey key;
  key.adaptive = adaptive;
  if (adaptive) {
    key.view = plan_view(view);
  } else {
    key.view.velocity = view.velocity;
    key.tessellation = settings.tessellation;
  }
  bool made = false;
  const physics::SphereMesh& sphere = sphere_.get(
      key,
      [&] {
        if (!adaptive) return physics::build_sphere_mesh(view.velocity, settings.tessellation);
        std::array<int, physics::kFaceCount> cells{};
        if (p.panorama) {
          const int n = std::clamp(
              static_cast<int>(2.0 * physics::sky_pixels_per_radian(p.sky_view)), 64, 2048);
          for (int f = 0; f < physics::kFaceCount; ++f) {
            physics::PerspectiveView fv;
            fv.orientation = physics::face_orientation(f);
            fv.width = fv.height = n;
            const auto c = physics::plan_face_cells(view.velocity, fv, kTessellationTargetPx, 16,
                                                    kMaxAdaptiveCells);
            for (std::size_t k = 0; k < cells.size(); ++k) cells[k] = std::max(cells[k], c[k]);
          }
        } else {
          cells = physics::plan_face_cells(view.velocity, p.pv, kTessellationTargetPx, 16,
                                           kMaxAdaptiveCells);
        }
        return physics::build_sphere_mesh(view.velocity, cells);
      },
      &made);
  if (made) {
    grouping_.clear();
    ++sphere_version_;
  }
  p.sphere = &sphere;
  if (p.path == FacePath::atlas) {
    TileCounts tiles{};
    for (std::size_t f = 0; f < tiles.size(); ++f)
      tiles[f] = std::max(1, p.atlas->tiles_per_face[f]);
    bool grouped = false;
    // Grouping reorders the sphere's indices (tile by tile).
    p.tile_ranges = &grouping_.get(
        tiles, [&] { return physics::group_by_tiles(sphere_.value(), tiles); }, &grouped);
    if (grouped) ++sphere_version_;  // the index order changed
  }
  p.sphere_version = sphere_version_;
  p.sphere_build_ms = ms_since(t0);
}

}  // namespace terrell::pipeline
