// Terrell service: the render workers. N threads, each owning one GL context (and one
// pipeline::Renderer and a small cache of uploaded scenes) for its whole life, fed by a
// bounded queue. A full queue refuses work at once (ErrorCode::overloaded) instead of queueing
// without bound; every task carries a deadline. A queued task goes to the waiting worker that
// rendered its place last (its scene, eye and background: the sky that worker's renderer keeps,
// pipeline/sky_cache.h) when there is one, else to any; it waits for that worker at most
// kAffinityWait, so a busy worker never holds the queue up. Thread-safe.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "renderer/context/context.h"
#include "service/frame_renderer.h"
#include "service/memory_budget.h"

namespace terrell::service {

struct PoolOptions {
  int workers = 1;
  std::size_t queue_capacity = 16;    // tasks waiting for a worker
  std::size_t scenes_per_worker = 8;  // uploaded scenes kept per context (LRU)
  // Bytes of uploaded scenes (buffers, textures with their mipmaps) kept per context, LRU; a
  // single scene over it is kept alone. llvmpipe keeps "GPU" memory in the process's RAM.
  std::size_t gpu_cache_bytes = 1u << 30;
  // When set, every uploaded scene also holds its bytes against this budget while it is cached.
  MemoryBudget* memory = nullptr;
  context::ContextOptions context;
  api::Limits limits;
  // A worker that falls idle after work gives the heaps' free pages back (allocator.h).
  bool release_idle_memory = true;
  // A worker that falls idle after work while the process's RSS has grown since start by more
  // than what `memory` accounts for (cached scenes, uploads, bodies) plus this remakes its GL
  // context: what the driver
  // keeps for a context (llvmpipe's compiled shader variants, its texture and scene pools)
  // goes with it, and its uploaded scenes are uploaded again when next asked for. 0: never.
  std::size_t recycle_rss_bytes = 0;
  // Each worker's sky cache (pipeline::Renderer::set_sky_cache_bytes); what it has allocated is
  // counted with `memory`'s use against recycle_rss_bytes.
  std::size_t sky_cache_bytes = pipeline::kDefaultSkyCacheBytes;
};

struct PoolStats {
  std::size_t queued = 0;
  int busy = 0;
  int workers_ready = 0;
  std::size_t gpu_scenes = 0;           // uploaded scenes cached, all workers
  std::size_t gpu_scene_bytes = 0;      // their bytes, all workers
  std::uint64_t contexts_recycled = 0;  // contexts remade for recycle_rss_bytes, all workers
};

class RenderPool final : public FrameRenderer {
 public:
  explicit RenderPool(PoolOptions options);
  ~RenderPool() override;  // stop()

  // Starts the workers and waits until each has made its context (or failed). Failing to make
  // any context is not fatal: ready() stays false, why() says why and render() answers
  // ErrorCode::unavailable.
  void start();
  // Stops taking work, finishes every queued and running task, joins the workers.
  void stop();
  // Stops every queued and running task at its next check (they fail with deadline_exceeded);
  // the pool keeps taking work. For a drain whose time is over.
  void cancel_all();

  Result<RenderResult> render(const RenderTask& task) override;

  bool ready() const;       // every worker has a context and the pool is accepting
  std::string why() const;  // the reason when not ready
  bool queue_full() const;
  PoolStats stats() const;
  int workers() const { return options_.workers; }
  std::size_t queue_capacity() const { return options_.queue_capacity; }
  context::ContextInfo context_info() const;  // of the first worker with a context

 private:
  struct Job;
  void worker_main(int index);
  // The worker's context and renderer, made (or the reason they could not be).
  struct WorkerGl {
    std::unique_ptr<context::Context> context;
    std::unique_ptr<pipeline::Renderer> renderer;
    std::string error;
  };
  WorkerGl make_worker_gl() const;
  bool over_recycle_bound() const;  // recycle_rss_bytes
  // The queued job worker `w` takes next (under mutex_): the first whose sky it holds, or that
  // no waiting worker holds, or that has waited kAffinityWait; end() when none.
  std::deque<std::shared_ptr<Job>>::iterator pick(int w);
  std::vector<std::uint64_t> last_place_;  // under mutex_: per worker, the sky it rendered last
  std::vector<bool> waiting_;              // under mutex_: per worker, waiting for a job
  std::vector<std::size_t> sky_bytes_;     // under mutex_: per worker, its sky cache's bytes
  std::uint64_t contexts_recycled_ = 0;    // under mutex_
  std::size_t rss_at_start_ = 0;           // under mutex_: the RSS once every worker was up

  PoolOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::vector<std::shared_ptr<Job>> running_;
  std::vector<std::thread> threads_;
  bool stopping_ = false;
  bool started_ = false;
  int ready_workers_ = 0;
  int finished_init_ = 0;
  int busy_ = 0;
  std::vector<std::size_t> gpu_scenes_;       // per worker
  std::vector<std::size_t> gpu_scene_bytes_;  // per worker
  std::string why_;
  context::ContextInfo info_;
  std::condition_variable init_cv_;
};

}  // namespace terrell::service
