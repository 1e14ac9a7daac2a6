// terrell_bench's "sequences" section (see sequence_bench.h).
#include "tests/bench/sequence_bench.h"

#include <cmath>

#include "tests/bench/median.h"

namespace terrell::bench {

std::vector<Sequence> standard_sequences() {
  Sequence sweep{"velocity sweep β 0 → 0.99", {}};
  const double eta = std::atanh(0.99);
  for (int k = 0; k < 48; ++k) sweep.steps.push_back({std::tanh(eta * k / 47.0), 0.0});
  Sequence pan{"360° pan at β 0.9", {}};
  for (int k = 0; k < 36; ++k) pan.steps.push_back({0.9, 10.0 * k});
  return {sweep, pan};
}

namespace {

struct Run {
  std::vector<double> ms, lookup;
  double first = 0;
  long long rendered = 0, reused = 0;
  int cached = 0;
};

bool run_once(pipeline::Renderer& r, const pipeline::UploadedScene& scene, const ViewOf& view_of,
              const Sequence& seq, int size, const pipeline::RenderSettings& settings, Run& out,
              std::string& error) {
  for (std::size_t k = 0; k < seq.steps.size(); ++k) {
    auto f = r.render(scene.gpu(), view_of(seq.steps[k], size), settings);
    if (!f) {
      error = f.error().message;
      return false;
    }
    if (k == 0) {
      out.first = f->timings.total;
    } else {
      out.ms.push_back(f->timings.total);
      out.lookup.push_back(f->timings.sphere + f->timings.readback);
    }
    out.rendered += f->tiles_rendered;
    out.reused += f->tiles_reused;
    out.cached += f->sky_cached ? 1 : 0;
  }
  return true;
}

}  // namespace

bool measure_sequence(pipeline::Renderer& renderer, const pipeline::UploadedScene& scene,
                      const std::string& scene_name, const ViewOf& view_of, const Sequence& seq,
                      int size, int rounds, SequenceRow& row, std::string& error) {
  row.scene = scene_name;
  row.sequence = seq.name;
  row.size = size;
  row.frames = static_cast<int>(seq.steps.size());
  pipeline::RenderSettings fresh, reuse, plain;
  reuse.sky_reuse = true;
  plain.method = pipeline::Method::plain;
  const std::size_t budget = renderer.sky_cache_stats().budget;
  // Warm-up: compiles every shader both ways use.
  Run warm;
  if (!run_once(renderer, scene, view_of, seq, size, fresh, warm, error)) return false;
  if (!run_once(renderer, scene, view_of, seq, size, reuse, warm, error)) return false;
  long long rendered = 0, reused = 0;
  for (int k = 0; k < rounds; ++k) {
    Run a, b, p;
    if (!run_once(renderer, scene, view_of, seq, size, fresh, a, error)) return false;
    renderer.set_sky_cache_bytes(0);  // a cold cache for each run
    renderer.set_sky_cache_bytes(budget);
    if (!run_once(renderer, scene, view_of, seq, size, reuse, b, error)) return false;
    if (!run_once(renderer, scene, view_of, seq, size, plain, p, error)) return false;
    row.fresh.push_back(median(a.ms));
    row.reuse.push_back(median(b.ms));
    row.lookup.push_back(median(b.lookup));
    row.plain.push_back(median(p.ms));
    row.reuse_first.push_back(b.first);
    rendered += b.rendered;
    reused += b.reused;
    row.frames_cached = b.cached;
  }
  const double frames = static_cast<double>(rounds) * row.frames;
  row.tiles_rendered = rendered / frames;
  row.tiles_reused = reused / frames;
  return true;
}

}  // namespace terrell::bench
