// Terrell service: the batch runner (see batch_runner.h).
#include "service/batch_runner.h"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "service/batch_folder.h"
#include "service/file_io.h"

namespace terrell::service {

namespace fs = std::filesystem;

std::vector<std::size_t> run_order(const std::string& scene_key,
                                   const std::vector<api::RenderRequest>& requests) {
  std::map<std::uint64_t, std::size_t> first;  // place -> the first frame there
  std::vector<std::size_t> group(requests.size()), order(requests.size());
  for (std::size_t n = 0; n < requests.size(); ++n) {
    const std::uint64_t place = sky_place(scene_key, requests[n]);
    group[n] = place == 0 ? n : first.emplace(place, n).first->second;
    order[n] = n;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return group[a] < group[b]; });
  return order;
}

BatchRunner::BatchRunner(BatchStore& store, FrameRenderer& renderer, SceneSource& scenes)
    : store_(store), renderer_(renderer), scenes_(scenes) {}

void BatchRunner::run() {
  for (;;) {
    store_.expire_due();
    std::shared_ptr<Batch> b;
    {
      std::unique_lock lk(store_.mu);
      const auto ready = [&] { return store_.stopping || !store_.queue.empty(); };
      if (store_.limits.ttl_s > 0) {
        store_.cv.wait_until(lk, store_.next_expiry, ready);
      } else {
        store_.cv.wait(lk, ready);
      }
      if (store_.stopping) return;
      if (store_.queue.empty()) continue;  // woken by the timer: an expiry pass
      b = store_.queue.front();
      b->running = true;
    }
    process(b);
    let_go(b);
    std::lock_guard lk(store_.mu);
    if (store_.stopping) return;
  }
}

void BatchRunner::let_go(const std::shared_ptr<Batch>& b) {
  std::string cancelled_marker;
  {
    std::lock_guard lk(store_.mu);
    if (b->cancelled && !b->failed && !b->removed) {
      cancelled_marker = marker_text("cancelled", b->bytes);
    }
  }
  // cancel() wrote the marker before the frame in progress landed: count that frame too.
  if (!cancelled_marker.empty()) {
    if (auto st = store_.write_state(*b, cancelled_marker, false); !st) {
      std::cerr << "terrell: batch " << b->id << ": " << st.error().message << "\n";
    }
  }
  std::optional<Result<fs::path>> moved;
  {
    std::lock_guard lk(store_.mu);
    const bool done =
        !b->removed && !b->cancelled && !b->failed && b->frames_done == b->frames.size();
    b->running = false;
    if (b->finished()) {
      b->requests.clear();
      b->requests.shrink_to_fit();
      store_.queue.erase(std::remove(store_.queue.begin(), store_.queue.end(), b),
                         store_.queue.end());
    }
    if (b->removed) {
      store_.removing.erase(b->id);
      moved = store_.move_away_locked(b->id);
    } else if (done) {
      store_.finished_at[b->id] = now_ns();
    }
  }
  if (moved && *moved) store_.discard(**moved);
}

bool BatchRunner::pause(const std::shared_ptr<Batch>& b, std::chrono::milliseconds d) {
  std::unique_lock lk(store_.mu);
  return store_.cv.wait_for(lk, d, [&] { return store_.stopping || b->cancelled; });
}

void BatchRunner::process(const std::shared_ptr<Batch>& b) {
  api::SceneSpec spec;
  if (!b->scene_builtin) {
    spec.kind = api::SceneSpec::Kind::files;
    spec.main_file = b->scene_main_file;
    for (const auto& key : b->scene_files) {
      auto bytes = read_file(b->dir / "scene" / key);
      if (!bytes)
        return store_.mark_failed(b, "scene file '" + key + "': " + bytes.error().message);
      spec.files[key] = std::move(*bytes);
    }
  }
  std::string key;
  auto scene = scenes_.load(spec, &key);
  spec.files.clear();
  if (!scene) return store_.mark_failed(b, "scene: " + scene.error().message);
  if (!*scene) return store_.mark_failed(b, "scene: not loaded");

  for (std::size_t n : run_order(key, b->requests)) {
    store_.expire_due();
    {
      std::lock_guard lk(store_.mu);
      if (store_.stopping || b->cancelled) return;
      if (b->frames[n].done) continue;
    }
    RenderTask task;
    task.scene = *scene;
    task.scene_key = key;
    task.request = b->requests[n];
    std::optional<Result<RenderResult>> result;
    for (;;) {
      result.emplace(renderer_.render(task));
      if (*result) break;
      const ErrorCode code = (*result).error().code;
      if (code == ErrorCode::overloaded || code == ErrorCode::deadline_exceeded) {
        if (pause(b, std::chrono::milliseconds(50))) return;
      } else if (code == ErrorCode::unavailable) {
        // No worker now (starting up or shutting down): not the batch's fault.
        if (pause(b, std::chrono::milliseconds(250))) return;
      } else {
        break;
      }
    }
    if (!*result) {
      return store_.mark_failed(b, "frame " + std::to_string(n) + ": " + (*result).error().message);
    }
    const RenderResult& r = **result;
    if (auto st = store_.store_frame(*b, n, r); !st)
      return store_.mark_failed(b, st.error().message);
    bool last = false;
    {
      std::lock_guard lk(store_.mu);
      last = b->frames_done + 1 == b->frames.size() && !b->cancelled && !b->removed;
    }
    // Persisted before the batch reads as done, so that done always has its marker.
    if (last) store_.mark_done(*b);
    std::lock_guard lk(store_.mu);
    FrameRecord& f = b->frames[n];
    f.done = true;
    f.timings = r.output.timings;
    f.tiles = r.output.tiles;
    f.queue_ms = r.queue_ms;
    f.time = b->requests[n].observer.time;
    f.proper_time = b->requests[n].observer.proper_time;
    ++b->frames_done;
    b->totals += f.timings;
    b->tile_totals += f.tiles;
  }
}

}  // namespace terrell::service
