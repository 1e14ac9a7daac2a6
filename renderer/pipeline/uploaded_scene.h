// Terrell pipeline: a scene uploaded to one GL context, as a GL-free handle for the code above
// the pipeline (the service's per-worker cache, the CLI). Move-only; its GL objects are deleted
// when it goes, so it must go on its context's thread with the context current.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "renderer/context/context.h"
#include "renderer/core/result.h"
#include "renderer/scene/scene.h"

namespace terrell::pipeline {

struct GpuScene;

class UploadedScene {
 public:
  // Uploads every mesh and texture; `scene` must outlive the upload. The context must be
  // current on the calling thread.
  static Result<UploadedScene> upload(const context::Context& context, const scene::Scene& scene);
  UploadedScene(UploadedScene&&) noexcept;
  UploadedScene& operator=(UploadedScene&&) noexcept;
  ~UploadedScene();

  const GpuScene& gpu() const;        // for Renderer::render
  const scene::Scene& scene() const;  // the CPU data it was uploaded from
  std::size_t gpu_bytes() const;      // buffers and textures, bytes
  std::uint64_t id() const;           // unique per upload in this process
  // Points the upload at the CPU data it reads while rendering (materials, instances, lights):
  // a cache that keeps GL objects only binds each job's own copy of the scene, then null.
  void rebind(const scene::Scene* scene);

 private:
  explicit UploadedScene(std::unique_ptr<GpuScene> gpu);
  std::unique_ptr<GpuScene> gpu_;
};

}  // namespace terrell::pipeline
