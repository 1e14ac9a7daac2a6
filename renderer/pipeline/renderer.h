// Terrell pipeline: the relativistic frame. Method `sphere` is Weiskopf's texture-based
// relativistic rendering (IEEE Visualization 1999):
//   1. the static scene is rendered normally six times, 90 degrees each, into the faces of a
//      cube around the eye (an off-screen back buffer), each copied to its own 2D texture
//      with glCopyTexSubImage2D;
//   2. a tessellated sphere around the eye carries texture coordinates from the inverse
//      aberration map (physics/sphere_mesh.h), rebuilt only when velocity or tessellation
//      change;
//   3. the sphere is drawn from its centre with the observer's orientation and field of view,
//      with OpenGL 1.1-style calls only (fixed-function texturing, client vertex arrays).
// Method `cubemap` draws the same sphere with the rest-frame direction itself as a cube-map
// texture coordinate (the hardware picks the face per fragment). Method `exact` computes each
// pixel's rest-frame direction in a fragment shader and samples the mipmapped cube map (no
// tessellation at all: the reference). Method `polygon` aberrates the scene's own vertices and
// draws the mesh directly (the baseline the paper argues against; its straight edges and
// unsubdivided triangles are its artifacts). Method `plain` draws the scene once with the
// observer's camera and no relativity: the reference for beta = 0 and the baseline for the
// relativistic overhead.
// Effects (Doppler colour, searchlight), exposure and tone mapping and the panoramic
// projections run in the sky pass (sky_pass.h) on linear half-float images.
// One Renderer per context; it keeps its render targets and sphere between frames. This header
// is GL-free (the types are frame.h's; the state is behind a pimpl).
#pragma once

#include <cstddef>
#include <memory>

#include "renderer/context/context.h"
#include "renderer/core/result.h"
#include "renderer/core/stop_token.h"
#include "renderer/physics/sphere_mesh.h"
#include "renderer/pipeline/driver_quirks.h"
#include "renderer/pipeline/frame.h"

namespace terrell::pipeline {

struct GpuScene;  // gpu_scene.h: a scene's GL objects (UploadedScene holds one)

// The sky cache's default byte budget per renderer (per render worker).
inline constexpr std::size_t kDefaultSkyCacheBytes = std::size_t{128} << 20;

class Renderer {
 public:
  // The context must be current on the calling thread for every call.
  static Result<Renderer> create(const context::Context& context);
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  ~Renderer();

  // `stop`: when it fires, the frame ends at the next check (between draw chunks, tiles, faces
  // and passes) with ErrorCode::deadline_exceeded; the GL state is left as after any frame.
  Result<Frame> render(const GpuScene& scene, const View& view, const RenderSettings& settings,
                       const StopToken& stop = {});

  // The sphere last used (for tests and for the interpolation-error report).
  const physics::SphereMesh& sphere() const;
  // Scene shader programs (one per set of material features used): kept now, and compiled
  // so far (ScenePass::variant_count, variants_compiled).
  std::size_t scene_programs() const;
  std::size_t scene_programs_compiled() const;
  // The driver quirks worked around: quirks_for(GL_RENDERER) from create(); tests set others.
  const DriverQuirks& quirks() const;
  void set_quirks(const DriverQuirks& quirks);
  // The sky cache (RenderSettings::sky_reuse): its byte budget covers its texture (linear half
  // float), depth buffer and, with FaceTransfer::copy, back buffer; 0 turns it off (frames on
  // the sky grid then render as without it). Changing it drops what the cache holds.
  void set_sky_cache_bytes(std::size_t bytes);
  struct SkyCacheStats {
    std::size_t budget = 0;   // bytes allowed
    std::size_t bytes = 0;    // bytes allocated now
    std::size_t tiles = 0;    // tiles held
    long long texels = 0;     // texels of the slots held
    long long evictions = 0;  // tiles evicted to make room, over the renderer's life
    long long repacks = 0;    // frames that packed their tiles afresh (SkyFrameTiles)
  };
  SkyCacheStats sky_cache_stats() const;

 private:
  Renderer();
  struct State;
  std::unique_ptr<State> s_;
};

// Live GL objects (textures, buffers, ...) over every context of the process.
long live_gl_objects();

}  // namespace terrell::pipeline
