// terrell_bench's "sequences" section: frame sequences at one place, rendered with the sky cache
// (RenderSettings::sky_reuse, a cold cache at the start of each run) and without, alternately,
// in one process: a 48-frame velocity sweep (beta 0 to 0.99, evenly spaced in rapidity) and a
// 36-frame 360-degree pan at beta 0.9. Per frame: the render call's wall time to readback
// (Frame::timings.total: planning included, encoding not).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "renderer/pipeline/renderer.h"
#include "renderer/pipeline/uploaded_scene.h"

namespace terrell::bench {

struct SequenceStep {
  double beta = 0.0;     // along -Z
  double yaw_deg = 0.0;  // the camera turned about +Y
};

struct Sequence {
  std::string name;
  std::vector<SequenceStep> steps;
};
std::vector<Sequence> standard_sequences();

struct SequenceRow {
  std::string scene, sequence;
  int size = 0;
  int frames = 0;
  // Per round, medians over frames 2..N: frame ms without and with the cache; with the cache,
  // its lookup + readback alone (Frame::timings sphere + readback); the plain frame (method
  // plain, the same views).
  std::vector<double> fresh, reuse, lookup, plain;
  std::vector<double> reuse_first;              // per round, the cached run's first frame
  double tiles_rendered = 0, tiles_reused = 0;  // per frame, the cached runs' mean
  int frames_cached = 0;                        // frames that went through the cache (last round)
};

// The view of step `s` for a scene (the bench's own placement of the eye).
using ViewOf = std::function<pipeline::View(const SequenceStep& s, int size)>;

// Runs `rounds` rounds of each sequence at each size, alternating with and without the cache;
// false with `error` set when a frame fails.
bool measure_sequence(pipeline::Renderer& renderer, const pipeline::UploadedScene& scene,
                      const std::string& scene_name, const ViewOf& view_of, const Sequence& seq,
                      int size, int rounds, SequenceRow& row, std::string& error);

}  // namespace terrell::bench
