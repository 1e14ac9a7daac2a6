// Terrell pipeline: the GL-free handle of an uploaded scene (see uploaded_scene.h).
#include "renderer/pipeline/uploaded_scene.h"

#include "renderer/pipeline/gpu_scene.h"

namespace terrell::pipeline {

Result<UploadedScene> UploadedScene::upload(const context::Context& context,
                                            const scene::Scene& scene) {
  auto gpu = upload_scene(context.gl(), scene);
  if (!gpu) return gpu.error();
  return UploadedScene(std::make_unique<GpuScene>(std::move(*gpu)));
}

UploadedScene::UploadedScene(std::unique_ptr<GpuScene> gpu) : gpu_(std::move(gpu)) {}
UploadedScene::UploadedScene(UploadedScene&&) noexcept = default;
UploadedScene& UploadedScene::operator=(UploadedScene&&) noexcept = default;
UploadedScene::~UploadedScene() = default;

const GpuScene& UploadedScene::gpu() const { return *gpu_; }
const scene::Scene& UploadedScene::scene() const { return *gpu_->scene; }
std::size_t UploadedScene::gpu_bytes() const { return gpu_->gpu_bytes; }
std::uint64_t UploadedScene::id() const { return gpu_->id; }
void UploadedScene::rebind(const scene::Scene* scene) { gpu_->scene = scene; }

}  // namespace terrell::pipeline
