// Terrell GL tests: what frames are judged against: the exact reference (method exact at 2
// texels per pixel, rendered at twice the size and box-filtered) and the hole sentinel.
#pragma once

#include <glm/glm.hpp>

#include "renderer/core/result.h"
#include "renderer/image/image.h"
#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/renderer.h"

namespace terrell::testing {

// The colour tests give uncovered pixels (RenderSettings::uncovered_color), and how many pixels
// of an image show it.
inline constexpr glm::vec4 kHoleColor{1.0f, 0.0f, 1.0f, 1.0f};
int count_holes(const image::Image8& im);

// The exact reference for view v: method exact at 2 texels per pixel, rendered at 2x and
// box-filtered to v's size.
Result<image::Image8> exact_reference(pipeline::Renderer& r, const pipeline::GpuScene& gpu,
                                      const pipeline::View& v);

}  // namespace terrell::testing
