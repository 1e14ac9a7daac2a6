// Terrell pipeline: the normal (non-relativistic) rendering of the static scene in its rest
// frame: glTF PBR metallic-roughness with punctual lights, shaded in linear light. Used for
// the six cube faces and for the plain single-pass reference frame.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/core/result.h"
#include "renderer/gl/objects.h"
#include "renderer/pipeline/fence_budget.h"
#include "renderer/pipeline/frame.h"
#include "renderer/pipeline/gpu_scene.h"

namespace terrell::pipeline {

// The documented default light rig, used when a scene has no KHR_lights_punctual lights.
// Fixed in the scene frame (world axes): a white key light shining down from +Y, +Z, +X,
// a dimmer fill from -X, -Z, and ambient irradiance.
struct DefaultRig {
  static constexpr float kKeyIntensity = 2.5f;   // lux, direction (-0.4, -0.8, -0.45)
  static constexpr float kFillIntensity = 0.8f;  // lux, direction (0.6, -0.3, 0.75)
  static constexpr float kAmbient = 0.25f;       // linear irradiance factor
};

struct SceneCamera {
  glm::mat4 view{1.0f};        // world -> eye
  glm::mat4 projection{1.0f};  // eye -> clip
  glm::vec3 eye{0.0f};         // world position (rest frame) for specular shading
  // Method polygon: the observer's velocity (beta, world axes); each vertex is drawn at its
  // aberrated direction from `eye` (view and projection are then the observer's). 0 = none.
  glm::vec3 aberration_beta{0.0f};
  // Scissor rectangle (x, y, width, height) in the bound framebuffer; width 0 = none.
  glm::ivec4 scissor{0, 0, 0, 0};
  // Moving bodies (frame.h), the observer at (motion->time, eye): each vertex of a moving
  // instance drawn at its retarded position, its texels' alpha the source's Doppler factor
  // 1 / (gamma_u (1 + u . n)) (1 for everything at rest). Null or empty: all at rest.
  const SceneMotion* motion = nullptr;
  // When given, moving instances draw these meshes (same indices: subdivided copies) instead.
  const std::vector<GpuMesh>* moving_meshes = nullptr;
};

class ScenePass {
 public:
  static Result<ScenePass> create(const gl::Api& gl);

  // Draws every instance with the camera into the bound framebuffer and viewport. Sets the
  // whole GL state it needs (depth, culling, blending); does not clear. Each material and
  // primitive is drawn by a program compiled for the features it uses (made at its first use
  // and kept); an error only if one of those cannot be compiled.
  // `meshes`, when given, replaces scene.meshes (same indices: the polygon method's
  // subdivided copies). `budget`, when given, counts each draw's primitives and fences the GL
  // work when it fills (DriverQuirks::fence_every_triangles).
  Status draw(const gl::Api& gl, const GpuScene& scene, const SceneCamera& camera,
              const std::vector<GpuMesh>* meshes = nullptr, FenceBudget* budget = nullptr) const;

  // Programs kept (at most kMaxVariants: the least recently used goes first), and compiled
  // so far, evicted ones included.
  std::size_t variant_count() const;
  std::size_t variants_compiled() const;
  static constexpr std::size_t kMaxVariants = 64;

 private:
  struct Locations;
  struct Variant;
  struct Variants;
  Result<Variant*> variant(const gl::Api& gl, std::uint64_t key) const;
  static void set_body_uniforms(const gl::Api& gl, const Locations& L, const BodyMotion& body,
                                const SceneCamera& camera);
  std::shared_ptr<Variants> variants_;  // the pass's own: one context, one thread
};

// The scene's bounds with every moving body's box where the eye at `eye` sees it (the retarded
// positions, or with motion.retarded false its place at motion.time); the scene's bounds when
// nothing moves. *nearest (when given): the distance from `eye` to the nearest moving box.
scene::Bounds seen_bounds(const GpuScene& gpu, const SceneMotion& motion, const glm::dvec3& eye,
                          double* nearest = nullptr);

// Near and far planes that hold the scene's bounds from `eye`.
glm::vec2 depth_range_for(const scene::Bounds& bounds, const glm::vec3& eye);

}  // namespace terrell::pipeline
