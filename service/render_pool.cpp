// Terrell service: render workers (see render_pool.h).
#include "service/render_pool.h"

#include <exception>
#include <list>
#include <utility>

#include "renderer/pipeline/gpu_scene.h"
#include "renderer/pipeline/renderer.h"

namespace terrell::service {

struct RenderPool::Job {
  RenderTask task;
  Clock::time_point enqueued;
  // The worker renders and reads back; the caller's thread encodes (RenderPool::render), so a
  // worker starts its next frame while the last one is still being encoded.
  std::promise<Result<std::pair<api::RenderedFrame, double>>> promise;  // frame, queue ms
  std::atomic<bool> abandoned{false};  // the caller gave up (deadline): skip if not started
};

RenderPool::RenderPool(PoolOptions options) : options_(std::move(options)) {
  if (options_.workers < 1) options_.workers = 1;
}

RenderPool::~RenderPool() { stop(); }

void RenderPool::start() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (started_) return;
  started_ = true;
  for (int i = 0; i < options_.workers; ++i) threads_.emplace_back([this, i] { worker_main(i); });
  init_cv_.wait(lock, [this] { return finished_init_ == options_.workers; });
}

void RenderPool::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
  // Workers that never made a context leave jobs behind: answer them.
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& job : queue_) {
    job->promise.set_value(make_error(ErrorCode::unavailable, "the service is shutting down"));
  }
  queue_.clear();
}

bool RenderPool::ready() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return started_ && !stopping_ && ready_workers_ == options_.workers;
}

std::string RenderPool::why() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return "shutting down";
  if (!started_) return "not started";
  if (ready_workers_ < options_.workers) {
    return std::to_string(ready_workers_) + " of " + std::to_string(options_.workers) +
           " render workers have a GL context: " + why_;
  }
  return {};
}

bool RenderPool::queue_full() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queue_.size() >= options_.queue_capacity;
}

PoolStats RenderPool::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return PoolStats{queue_.size(), busy_, ready_workers_, gpu_scenes_};
}

context::ContextInfo RenderPool::context_info() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return info_;
}

Result<RenderResult> RenderPool::render(const RenderTask& task) {
  auto job = std::make_shared<Job>();
  job->task = task;
  job->enqueued = Clock::now();
  auto future = job->promise.get_future();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return make_error(ErrorCode::unavailable, "the service is shutting down");
    if (ready_workers_ == 0) {
      return make_error(ErrorCode::unavailable, "no render worker has a GL context: " + why_);
    }
    if (queue_.size() >= options_.queue_capacity) {
      return make_error(ErrorCode::overloaded, "all " + std::to_string(options_.workers) +
                                                   " render workers are busy and the queue of " +
                                                   std::to_string(options_.queue_capacity) +
                                                   " is full");
    }
    queue_.push_back(job);
  }
  cv_.notify_one();
  if (future.wait_until(task.deadline) != std::future_status::ready) {
    job->abandoned = true;
    return make_error(ErrorCode::deadline_exceeded,
                      "the render did not finish before the request's deadline");
  }
  auto rendered = future.get();
  if (!rendered) return rendered.error();
  auto out = api::encode_frame(std::move(rendered->first));
  if (!out) return out.error();
  return RenderResult{std::move(*out), rendered->second};
}

namespace {

// One worker's uploaded scenes, least recently used last.
struct GpuCache {
  struct Entry {
    std::string key;
    std::shared_ptr<const scene::Scene> scene;  // keeps the CPU data the GpuScene points to alive
    pipeline::GpuScene gpu;
  };
  std::list<Entry> entries;
};

}  // namespace

void RenderPool::worker_main(int index) {
  std::unique_ptr<context::Context> ctx;
  std::unique_ptr<pipeline::Renderer> renderer;
  {
    std::string error;
    auto c = context::create_context(options_.context);
    if (c) {
      auto r = pipeline::Renderer::create(**c);
      if (r) {
        ctx = std::move(*c);
        renderer = std::make_unique<pipeline::Renderer>(std::move(*r));
      } else {
        error = r.error().message;
      }
    } else {
      error = c.error().message;
    }
    std::unique_lock<std::mutex> lock(mutex_);
    if (ctx) {
      ++ready_workers_;
      if (info_.renderer.empty()) info_ = ctx->info();
    } else {
      why_ = error;
    }
    ++finished_init_;
    init_cv_.notify_all();
    if (!ctx) return;  // this worker takes no jobs; /readyz reports why
  }
  (void)index;
  GpuCache cache;
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) break;  // stopping and drained
      job = queue_.front();
      queue_.pop_front();
      ++busy_;
    }
    Result<std::pair<api::RenderedFrame, double>> result =
        make_error(ErrorCode::internal, "not rendered");
    try {
      const double queue_ms =
          std::chrono::duration<double, std::milli>(Clock::now() - job->enqueued).count();
      if (job->abandoned || Clock::now() > job->task.deadline) {
        result =
            make_error(ErrorCode::deadline_exceeded, "the request's deadline passed in the queue");
      } else {
        auto it = cache.entries.begin();
        for (; it != cache.entries.end(); ++it) {
          if (it->key == job->task.scene_key && it->scene == job->task.scene) break;
        }
        Status ok;
        if (it == cache.entries.end()) {
          auto gpu = pipeline::upload_scene(ctx->gl(), *job->task.scene);
          if (gpu) {
            cache.entries.push_front({job->task.scene_key, job->task.scene, std::move(*gpu)});
            while (cache.entries.size() > options_.scenes_per_worker) cache.entries.pop_back();
          } else {
            ok = gpu.error();
          }
        } else {
          cache.entries.splice(cache.entries.begin(), cache.entries, it);
        }
        if (!ok) {
          result = ok.error();
        } else {
          auto out = api::render_frame(*renderer, cache.entries.front().gpu, job->task.request,
                                       options_.limits);
          if (out) {
            result = std::make_pair(std::move(*out), queue_ms);
          } else {
            result = out.error();
          }
        }
      }
    } catch (const std::exception& e) {
      result = make_error(ErrorCode::internal, std::string("render worker: ") + e.what());
    } catch (...) {
      result = make_error(ErrorCode::internal, "render worker: unknown exception");
    }
    job->promise.set_value(std::move(result));
    std::lock_guard<std::mutex> lock(mutex_);
    --busy_;
    gpu_scenes_ = cache.entries.size();  // approximate over workers: the last one to finish
  }
  cache.entries.clear();  // GL objects go while the context is current
  renderer.reset();
}

}  // namespace terrell::service
