// Terrell service: render workers (see render_pool.h).
#include "service/render_pool.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <functional>
#include <list>
#include <string>
#include <utility>

#include "renderer/pipeline/renderer.h"
#include "renderer/pipeline/uploaded_scene.h"
#include "service/allocator.h"
#include "service/scene_store.h"

namespace terrell::service {

struct RenderPool::Job {
  RenderTask task;
  Clock::time_point enqueued;
  std::uint64_t place = 0;  // sky_place(); 0: none
  // The worker renders and reads back; the caller's thread encodes (RenderPool::render), so a
  // worker starts its next frame while the last one is still being encoded.
  std::promise<Result<std::pair<RenderedFrame, double>>> promise;  // frame, queue ms
  std::atomic<bool> abandoned{false};  // the caller gave up (deadline): skip if not started
};

namespace {

// How long a job waits for the idle worker that holds its sky to take it before any worker may.
constexpr std::chrono::milliseconds kAffinityWait{10};

}  // namespace

RenderPool::RenderPool(PoolOptions options) : options_(std::move(options)) {
  if (options_.workers < 1) options_.workers = 1;
  last_place_.assign(static_cast<std::size_t>(options_.workers), 0);
  sky_bytes_.assign(static_cast<std::size_t>(options_.workers), 0);
  waiting_.assign(static_cast<std::size_t>(options_.workers), false);
  gpu_scenes_.assign(static_cast<std::size_t>(options_.workers), 0);
  gpu_scene_bytes_.assign(static_cast<std::size_t>(options_.workers), 0);
}

RenderPool::~RenderPool() { stop(); }

void RenderPool::start() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (started_) return;
  started_ = true;
  for (int i = 0; i < options_.workers; ++i) threads_.emplace_back([this, i] { worker_main(i); });
  init_cv_.wait(lock, [this] { return finished_init_ == options_.workers; });
  rss_at_start_ = process_rss_bytes();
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
  PoolStats st{queue_.size(), busy_, ready_workers_, 0, 0, contexts_recycled_};
  for (const std::size_t n : gpu_scenes_) st.gpu_scenes += n;
  for (const std::size_t n : gpu_scene_bytes_) st.gpu_scene_bytes += n;
  return st;
}

void RenderPool::cancel_all() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& job : queue_) job->abandoned = true;
  for (auto& job : running_) job->abandoned = true;
}

context::ContextInfo RenderPool::context_info() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return info_;
}

Result<RenderResult> RenderPool::render(const RenderTask& task) {
  auto job = std::make_shared<Job>();
  job->task = task;
  job->enqueued = Clock::now();
  job->place = sky_place(task.scene_key, task.request);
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
  cv_.notify_all();  // the worker that holds the job's sky takes it, if it is waiting
  if (future.wait_until(task.deadline) != std::future_status::ready) {
    // A queued job leaves the queue now; a running one stops at its worker's next check.
    std::lock_guard<std::mutex> lock(mutex_);
    job->abandoned = true;
    queue_.erase(std::remove(queue_.begin(), queue_.end(), job), queue_.end());
    return make_error(ErrorCode::deadline_exceeded,
                      "the render did not finish before the request's deadline");
  }
  auto rendered = future.get();
  if (!rendered) return rendered.error();
  auto out = encode_frame(std::move(rendered->first));
  if (!out) return out.error();
  return RenderResult{std::move(*out), rendered->second};
}

namespace {

// One worker's uploaded scenes, least recently used last, bounded in count and bytes. An entry
// keeps no CPU data: the renderer reads materials, instances and lights through the upload,
// which is bound to the job's own scene (alive for the job) while it renders. Keys are
// content-addressed ("sha256:...", "builtin:..."), so a key names one content.
class GpuCache {
 public:
  explicit GpuCache(const PoolOptions& options) : options_(options) {}
  ~GpuCache() { entries_.clear(); }  // before the context goes: GL objects are deleted here

  // The uploaded scene for the task, uploading it (and evicting) when it is not here.
  Result<pipeline::UploadedScene*> get(const context::Context& context, const RenderTask& task) {
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->key != task.scene_key) continue;
      entries_.splice(entries_.begin(), entries_, it);
      return &entries_.front().gpu;
    }
    // While it uploads, the driver also holds a working copy of the image it is making
    // mipmaps for (llvmpipe: up to the image's size again), one image at a time.
    const std::size_t estimate = upload_estimate(*task.scene);
    std::size_t largest_image = 0;
    for (const auto& im : task.scene->images)
      largest_image = std::max(largest_image, im.rgba8.size());
    auto held = hold(estimate + largest_image);
    if (!held) return held.error();
    auto gpu = pipeline::UploadedScene::upload(context, *task.scene);
    if (!gpu) return gpu.error();
    held->shrink_to(estimate);
    if (gpu->gpu_bytes() > estimate) {
      (void)held->grow(gpu->gpu_bytes() - estimate, "the uploaded scene");  // best effort
    }
    entries_.push_front({task.scene_key, std::move(*gpu), std::move(*held), 0});
    entries_.front().bytes = std::max(estimate, entries_.front().gpu.gpu_bytes());
    bytes_ += entries_.front().bytes;
    // The newest entry stays even when it alone is over the bytes (one scene is bounded by the
    // scene limits); the others go.
    while (entries_.size() > options_.scenes_per_worker ||
           (entries_.size() > 1 && bytes_ > options_.gpu_cache_bytes)) {
      pop();
    }
    return &entries_.front().gpu;
  }
  std::size_t count() const { return entries_.size(); }
  std::size_t bytes() const { return bytes_; }
  // Lets go of every uploaded scene (and its reservation): the memory budget refused somebody
  // since the last look, and what this idle worker caches is the memory others wait for.
  void yield_to_pressure() {
    if (options_.memory == nullptr) return;
    const std::uint64_t refusals = options_.memory->refusals();
    if (refusals == refusals_seen_) return;
    refusals_seen_ = refusals;
    while (!entries_.empty()) pop();
  }

 private:
  struct Entry {
    std::string key;
    pipeline::UploadedScene gpu;
    MemoryBudget::Reservation memory;
    std::size_t bytes = 0;
  };

  // What uploading the scene will allocate at least: its vertex and index arrays and every
  // image with mipmaps (4/3) in one colour space. A texture used both as sRGB and as linear
  // data is uploaded twice; the reservation grows to the upload's gpu_bytes() after it.
  static std::size_t upload_estimate(const scene::Scene& scene) {
    std::size_t images = 0;
    for (const auto& im : scene.images) images += im.rgba8.size();
    return scene_memory_bytes(scene) + images / 3;
  }

  // Room for `bytes` more: evicts least recently used entries to stay within the cache's bytes,
  // and until the service's memory budget (if any) can hold them.
  Result<MemoryBudget::Reservation> hold(std::size_t bytes) {
    while (!entries_.empty() && bytes_ + bytes > options_.gpu_cache_bytes) pop();
    if (options_.memory == nullptr) return MemoryBudget::Reservation();
    for (;;) {
      auto r = options_.memory->reserve(bytes, "uploading the scene");
      if (r || entries_.empty()) return r;
      pop();
    }
  }

  void pop() {
    bytes_ -= entries_.back().bytes;
    entries_.pop_back();
  }

  const PoolOptions& options_;
  std::list<Entry> entries_;
  std::size_t bytes_ = 0;
  std::uint64_t refusals_seen_ = 0;
};

// Renders one job on this worker: its scene uploaded (or cached), the frame read back. The
// job's deadline and its abandoned flag stop the render between draw chunks.
Result<std::pair<RenderedFrame, double>> render_job(const context::Context& context,
                                                    pipeline::Renderer& renderer, GpuCache& cache,
                                                    const RenderTask& task,
                                                    Clock::time_point enqueued,
                                                    const std::atomic<bool>& abandoned,
                                                    const api::Limits& limits) {
  const double queue_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - enqueued).count();
  if (abandoned || Clock::now() > task.deadline) {
    return make_error(ErrorCode::deadline_exceeded, "the request's deadline passed in the queue");
  }
  auto gpu = cache.get(context, task);
  if (!gpu) return gpu.error();
  (*gpu)->rebind(task.scene.get());  // alive for this job (RenderTask::scene)
  const StopToken stop{task.deadline, &abandoned};
  auto out = render_frame(renderer, **gpu, task.request, limits, stop);
  (*gpu)->rebind(nullptr);
  if (!out) return out.error();
  return std::make_pair(std::move(*out), queue_ms);
}

}  // namespace

RenderPool::WorkerGl RenderPool::make_worker_gl() const {
  WorkerGl gl;
  auto c = context::create_context(options_.context);
  if (!c) {
    gl.error = c.error().message;
    return gl;
  }
  auto r = pipeline::Renderer::create(**c);
  if (!r) {
    gl.error = r.error().message;
    return gl;
  }
  gl.context = std::move(*c);
  gl.renderer = std::make_unique<pipeline::Renderer>(std::move(*r));
  gl.renderer->set_sky_cache_bytes(options_.sky_cache_bytes);
  return gl;
}

namespace {
// How long a worker waits without work before it remakes its context (recycle_rss_bytes).
constexpr std::chrono::seconds kRecycleIdle{2};
}  // namespace

std::deque<std::shared_ptr<RenderPool::Job>>::iterator RenderPool::pick(int w) {
  const auto now = Clock::now();
  for (auto it = queue_.begin(); it != queue_.end(); ++it) {
    const Job& j = **it;
    if (j.place == 0 || j.place == last_place_[static_cast<std::size_t>(w)] ||
        now - j.enqueued >= kAffinityWait) {
      return it;
    }
    bool held_by_waiting = false;
    for (std::size_t u = 0; u < last_place_.size(); ++u) {
      held_by_waiting =
          held_by_waiting || (static_cast<int>(u) != w && waiting_[u] && last_place_[u] == j.place);
    }
    if (!held_by_waiting) return it;
  }
  return queue_.end();
}

bool RenderPool::over_recycle_bound() const {
  if (options_.recycle_rss_bytes == 0) return false;
  std::size_t accounted = options_.memory != nullptr ? options_.memory->used() : 0;
  std::size_t floor = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    floor = rss_at_start_;
    for (std::size_t b : sky_bytes_) accounted += b;
  }
  return process_rss_bytes() > floor + accounted + options_.recycle_rss_bytes;
}

void RenderPool::worker_main(int index) {
  WorkerGl gl = make_worker_gl();
  {
    std::unique_lock<std::mutex> lock(mutex_);
    if (gl.context) {
      ++ready_workers_;
      if (info_.renderer.empty()) info_ = gl.context->info();
    } else {
      why_ = gl.error;
    }
    ++finished_init_;
    init_cv_.notify_all();
    if (!gl.context) return;  // this worker takes no jobs; /readyz reports why
  }
  const auto w = static_cast<std::size_t>(index);
  auto cache = std::make_unique<GpuCache>(options_);
  // Remakes the context (recycle_rss_bytes). The cache's and the renderer's GL objects go
  // first, while the old context is current. False when no new context could be made.
  const auto recycle = [&](WorkerGl& g, std::unique_ptr<GpuCache>& c) {
    c.reset();
    g = WorkerGl{};
    g = make_worker_gl();
    c = std::make_unique<GpuCache>(options_);
    std::lock_guard<std::mutex> lock(mutex_);
    gpu_scenes_[w] = 0;
    gpu_scene_bytes_[w] = 0;
    sky_bytes_[w] = 0;
    if (g.context) {
      ++contexts_recycled_;
      return true;
    }
    --ready_workers_;
    why_ = "a render worker could not remake its GL context: " + g.error;
    if (ready_workers_ == 0) {  // nobody is left to take what was queued meanwhile
      for (auto& job : queue_) job->promise.set_value(make_error(ErrorCode::unavailable, why_));
      queue_.clear();
    }
    return false;
  };
  bool worked = false;  // since the worker last gave free memory back
  // The context is looked at once the worker has been idle for kRecycleIdle after work, so
  // that a worker between the requests of a busy client keeps its compiled shaders.
  bool unchecked = false;  // work since the worker last looked at recycle_rss_bytes
  auto last_job = Clock::now();
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // Idle, the worker looks at the memory budget twice a second (yield_to_pressure), once
      // after work gives the heaps' free pages back (return_free_memory), and once idle for
      // kRecycleIdle after work remakes its context if the process is over recycle_rss_bytes.
      waiting_[w] = true;
      while (!cv_.wait_for(lock,
                           queue_.empty() ? std::chrono::milliseconds(500) : kAffinityWait / 2,
                           [&] { return stopping_ || pick(index) != queue_.end(); })) {
        if (!queue_.empty()) continue;  // a job waits for the worker that holds its sky
        lock.unlock();
        if (unchecked && Clock::now() - last_job >= kRecycleIdle) {
          unchecked = false;
          if (over_recycle_bound()) {
            if (!recycle(gl, cache)) return;  // no context: this worker takes no more jobs
            worked = true;                    // what the old context held is free now
          }
        }
        if (std::exchange(worked, false) && options_.release_idle_memory) return_free_memory();
        cache->yield_to_pressure();
        lock.lock();
        gpu_scenes_[w] = cache->count();
        gpu_scene_bytes_[w] = cache->bytes();
      }
      waiting_[w] = false;
      if (queue_.empty()) break;  // stopping and drained
      auto picked = pick(index);
      if (picked == queue_.end()) picked = queue_.begin();  // stopping: any
      job = *picked;
      queue_.erase(picked);
      if (job->place != 0) last_place_[w] = job->place;
      running_.push_back(job);
      ++busy_;
    }
    Result<std::pair<RenderedFrame, double>> result =
        make_error(ErrorCode::internal, "not rendered");
    try {
      result = render_job(*gl.context, *gl.renderer, *cache, job->task, job->enqueued,
                          job->abandoned, options_.limits);
    } catch (const std::exception& e) {
      result = make_error(ErrorCode::internal, std::string("render worker: ") + e.what());
    } catch (...) {
      result = make_error(ErrorCode::internal, "render worker: unknown exception");
    }
    job->promise.set_value(std::move(result));
    worked = true;
    unchecked = true;
    last_job = Clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    running_.erase(std::remove(running_.begin(), running_.end(), job), running_.end());
    --busy_;
    gpu_scenes_[w] = cache->count();
    gpu_scene_bytes_[w] = cache->bytes();
    sky_bytes_[w] = gl.renderer->sky_cache_stats().bytes;
  }
  cache.reset();  // GL objects go while the context is current
  gl.renderer.reset();
  std::lock_guard<std::mutex> lock(mutex_);
  gpu_scenes_[w] = 0;
  gpu_scene_bytes_[w] = 0;
}

}  // namespace terrell::service
