// Terrell service: batches of frames on disk and their runner (see batch_manager.h). The
// pieces: batch_folder.h (a batch folder's layout), batch_spec.h (its spec.json),
// batch_store.h (the batches in memory and on disk), batch_runner.h (the thread that renders)
// and tar_stream.h (the archive).
#include "service/batch_manager.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <system_error>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "api/timings_json.h"
#include "service/batch_folder.h"
#include "service/batch_runner.h"
#include "service/batch_spec.h"
#include "service/batch_store.h"
#include "service/file_io.h"
#include "service/tar_stream.h"

namespace terrell::service {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;  // written (keys in a readable order)

const char* to_string(BatchState state) {
  switch (state) {
    case BatchState::queued: return "queued";
    case BatchState::running: return "running";
    case BatchState::done: return "done";
    case BatchState::failed: return "failed";
    case BatchState::cancelled: return "cancelled";
  }
  return "unknown";
}

struct BatchManager::Impl {
  Impl(std::string dir, FrameRenderer& r, SceneSource& s, BatchLimits l)
      : store(std::move(dir), l), scenes(s), runner(store, r, s) {}

  BatchStore store;
  SceneSource& scenes;
  BatchRunner runner;
  std::mutex lifecycle_mu;  // start() / stop()
  std::thread thread;       // runs runner.run() from start() to stop()
};

// ---- public interface ------------------------------------------------------------------

BatchManager::BatchManager(std::string data_dir, FrameRenderer& renderer, SceneSource& scenes,
                           BatchLimits limits)
    : impl_(std::make_unique<Impl>(std::move(data_dir), renderer, scenes, limits)) {}

BatchManager::~BatchManager() { stop(); }

Status BatchManager::start() {
  BatchStore& m = impl_->store;
  std::lock_guard life(impl_->lifecycle_mu);
  if (impl_->thread.joinable()) return {};
  std::error_code ec;
  fs::create_directories(m.batches_dir, ec);
  if (ec || !fs::is_directory(m.batches_dir, ec)) {
    return make_error(ErrorCode::io, "data folder '" + m.data_dir.string() +
                                         "' cannot be used: cannot create '" +
                                         m.batches_dir.string() + "'" +
                                         (ec ? ": " + ec.message() : std::string()));
  }
  const fs::path probe = m.batches_dir / (".probe-" + new_id());
  if (auto st = write_file(probe, "probe", false); !st) {
    ::unlink(probe.c_str());
    return make_error(ErrorCode::io, "data folder '" + m.data_dir.string() +
                                         "' is not writable: " + st.error().message);
  }
  if (::unlink(probe.c_str()) != 0) {
    return io_error("data folder is not writable: cannot remove", probe, errno);
  }

  BatchStore::Scan found;
  if (auto st = m.scan(found); !st) return st;

  std::lock_guard lk(m.mu);
  for (auto& b : found.loaded) {
    auto& slot = m.batches.emplace(b->id, b).first->second;
    if (!slot->finished() && std::find(m.queue.begin(), m.queue.end(), slot) == m.queue.end()) {
      m.queue.push_back(slot);
    }
  }
  for (const auto& [id, at] : found.finished_at) m.finished_at.emplace(id, at);
  // What is on disk now, batches created before start() included (their folders were listed).
  m.used_bytes = found.bytes;
  m.sort_queue_locked();
  m.started = true;
  m.next_expiry = {};  // the first expiry pass runs at once, on the runner
  m.stopping = false;
  impl_->thread = std::thread([this] { impl_->runner.run(); });
  return {};
}

void BatchManager::stop() {
  BatchStore& m = impl_->store;
  std::lock_guard life(impl_->lifecycle_mu);
  if (!impl_->thread.joinable()) return;
  {
    std::lock_guard lk(m.mu);
    m.stopping = true;
  }
  m.cv.notify_all();
  impl_->thread.join();
}

Result<std::string> BatchManager::create(const api::BatchBody& body, const std::string& owner) {
  BatchStore& m = impl_->store;
  if (body.frames.empty()) {
    return make_error(ErrorCode::invalid_argument, "a batch needs at least one frame", "frames");
  }
  for (std::size_t n = 0; n < body.frames.size(); ++n) {
    if (auto field = non_finite_field(body.frames[n])) {
      const std::string path = "frames[" + std::to_string(n) + "]." + *field;
      return make_error(ErrorCode::invalid_argument, path + " must be finite", path);
    }
  }
  api::SceneSpec scene = body.scene;
  if (scene.kind == api::SceneSpec::Kind::id) {
    auto files = impl_->scenes.files_for(scene.id);
    if (!files) return files.error();
    if (files->kind != api::SceneSpec::Kind::files) {
      return make_error(ErrorCode::internal, "stored scene '" + scene.id + "' has no files");
    }
    scene = std::move(*files);
  }
  if (scene.kind == api::SceneSpec::Kind::files) {
    if (scene.files.empty()) {
      return make_error(ErrorCode::invalid_argument, "the scene has no files", "scene");
    }
    for (const auto& entry : scene.files) {
      if (!safe_key(entry.first)) {
        return make_error(ErrorCode::invalid_argument,
                          "scene file name '" + entry.first +
                              "' must be a relative path without '.' or '..' parts",
                          "scene");
      }
    }
    if (!scene.main_file.empty() && !scene.files.count(scene.main_file)) {
      return make_error(ErrorCode::invalid_argument,
                        "scene main file '" + scene.main_file + "' is not among its files",
                        "scene");
    }
  }

  const std::string id = new_id();
  const std::string spec_text = make_spec(id, body, scene, owner);
  // Checked before anything is written: a refused batch leaves nothing behind.
  const std::uint64_t need = BatchStore::bytes_to_store(body, scene, spec_text);
  if (auto st = m.check_free_space(need); !st) return st.error();
  {
    std::lock_guard lk(m.mu);
    if (m.queue.size() + m.reserved >= m.limits.max_batches_queued) {
      return make_error(ErrorCode::overloaded, std::to_string(m.queue.size() + m.reserved) +
                                                   " batches are waiting (the limit is " +
                                                   std::to_string(m.limits.max_batches_queued) +
                                                   "); try again later");
    }
    if (m.over_quota_locked(need)) {
      return make_error(ErrorCode::insufficient_storage,
                        "the batch folders are over their quota (" + m.quota_text_locked() +
                            ", this batch needs " + std::to_string(need) +
                            "): delete finished batches or wait for them to expire");
    }
    ++m.reserved;
    m.reserved_bytes += need;
  }
  Status stored = m.persist(id, body, scene, spec_text);
  std::shared_ptr<Batch> b;
  if (stored) {
    try {
      b = batch_from_spec(id, m.batches_dir / id, spec_text);
    } catch (const std::exception& e) {
      std::error_code ignored;
      fs::remove_all(m.batches_dir / id, ignored);
      stored = make_error(ErrorCode::internal,
                          std::string("batch spec does not round-trip: ") + e.what());
    }
  }
  std::lock_guard lk(m.mu);
  --m.reserved;
  m.reserved_bytes -= need;
  if (!stored) return stored.error();
  m.used_bytes += need;
  b->bytes = need;
  auto& slot = m.batches.emplace(id, b).first->second;
  m.queue.push_back(slot);
  m.cv.notify_all();
  return id;
}

namespace {

// A batch's status (BatchStore::mu held).
BatchStatus status_of(const Batch& batch) {
  BatchStatus s;
  s.id = batch.id;
  s.owner = batch.owner;
  s.frames_done = batch.frames_done;
  s.frames_total = batch.frames.size();
  s.totals = batch.totals;
  s.tiles = batch.tile_totals;
  s.error = batch.error;
  if (batch.cancelled) {
    s.state = BatchState::cancelled;
  } else if (batch.failed) {
    s.state = BatchState::failed;
  } else if (batch.frames_done == batch.frames.size()) {
    s.state = BatchState::done;
  } else if (batch.running) {
    s.state = BatchState::running;
  } else {
    s.state = BatchState::queued;
  }
  return s;
}

}  // namespace

Result<BatchStatus> BatchManager::status(const std::string& id) const {
  auto b = impl_->store.find(id);
  if (!b) return b.error();
  std::lock_guard lk(impl_->store.mu);
  return status_of(**b);
}

std::vector<BatchStatus> BatchManager::list(const std::string& owner, std::size_t limit) const {
  BatchStore& store = impl_->store;
  std::set<std::string> ids;
  {
    std::lock_guard lk(store.mu);
    for (const auto& [id, batch] : store.batches) ids.insert(id);
    for (const auto& [id, at] : store.finished_at) ids.insert(id);
  }
  std::vector<std::pair<std::int64_t, BatchStatus>> found;
  for (const std::string& id : ids) {
    auto b = store.find(id);
    if (!b) continue;  // removed or expired since
    std::lock_guard lk(store.mu);
    if ((*b)->owner != owner) continue;
    found.emplace_back((*b)->created_at_ns, status_of(**b));
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second.id > b.second.id;
  });
  std::vector<BatchStatus> out;
  for (std::size_t i = 0; i < found.size() && i < limit; ++i) out.push_back(found[i].second);
  return out;
}

Result<std::vector<std::uint8_t>> BatchManager::frame(const std::string& id, std::size_t n,
                                                      std::string* content_type) const {
  auto b = impl_->store.find(id);
  if (!b) return b.error();
  fs::path path;
  api::ImageFormat format;
  {
    std::lock_guard lk(impl_->store.mu);
    const Batch& batch = **b;
    if (n >= batch.frames.size()) {
      return make_error(ErrorCode::not_found,
                        "batch '" + id + "' has " + std::to_string(batch.frames.size()) +
                            " frames (no frame " + std::to_string(n) + ")",
                        "frame");
    }
    if (!batch.frames[n].done) {
      return make_error(ErrorCode::not_found,
                        "frame " + std::to_string(n) + " of batch '" + id + "' is not done yet",
                        "frame");
    }
    format = batch.formats[n];
    path = batch.dir / "frames" / frame_name(n, format);
  }
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  if (content_type) *content_type = api::content_type(format);
  return bytes;
}

Result<std::vector<BodyPart>> BatchManager::archive(const std::string& id) {
  auto found = impl_->store.find(id);
  if (!found) return found.error();
  Batch& b = **found;
  std::vector<std::pair<std::size_t, FrameRecord>> done;
  pipeline::StageTimings totals;
  std::size_t frames_done = 0;
  {
    std::lock_guard lk(impl_->store.mu);
    for (std::size_t n = 0; n < b.frames.size(); ++n) {
      if (b.frames[n].done) done.emplace_back(n, b.frames[n]);
    }
    totals = b.totals;
    frames_done = b.frames_done;
  }
  // Finished frames are immutable, so their sizes now are their sizes when sent.
  const std::int64_t mtime = static_cast<std::int64_t>(std::time(nullptr));
  TarStream tar;
  ojson list = ojson::array();
  for (const auto& [n, record] : done) {
    const std::string name = frame_name(n, b.formats[n]);
    const fs::path file = b.dir / "frames" / name;
    std::error_code ec;
    const auto size = fs::file_size(file, ec);
    if (ec) {
      return make_error(ErrorCode::not_found,
                        "frame " + std::to_string(n) + " of batch '" + id + "' is gone");
    }
    if (auto st = tar.add_file(name, file, size, mtime); !st) return st.error();
    ojson entry;
    entry["frame"] = n;
    entry["file"] = name;
    entry["time"] = record.time;
    if (record.proper_time) entry["proper_time"] = *record.proper_time;
    entry["queue_ms"] = record.queue_ms;
    entry["timings"] = api::timings_to_json(record.timings);
    list.push_back(std::move(entry));
  }
  ojson summary;
  summary["batch"] = id;
  summary["frames_done"] = frames_done;
  summary["frames_total"] = b.frames.size();
  summary["frames"] = std::move(list);
  summary["totals"] = api::timings_to_json(totals);
  if (auto st = tar.add_bytes("timings.json", summary.dump(2) + "\n", mtime); !st) {
    return st.error();
  }
  return std::move(tar).finish();
}

Status BatchManager::cancel(const std::string& id) {
  BatchStore& m = impl_->store;
  auto found = m.find(id);
  if (!found) return found.error();
  const auto& b = *found;
  {
    std::lock_guard lk(m.mu);
    if (b->finished()) return {};  // done, failed or already cancelled: nothing to stop
  }
  std::uint64_t bytes = 0;
  {
    std::lock_guard lk(m.mu);
    bytes = b->bytes;
  }
  if (auto st = m.write_state(*b, marker_text("cancelled", bytes), false); !st) {
    return make_error(ErrorCode::io, "cannot cancel batch '" + id + "': " + st.error().message);
  }
  {
    std::lock_guard lk(m.mu);
    b->cancelled = true;
    if (!b->removed) m.finished_at[id] = now_ns();
    if (!b->running) m.queue.erase(std::remove(m.queue.begin(), m.queue.end(), b), m.queue.end());
  }
  m.cv.notify_all();
  return {};
}

Status BatchManager::remove(const std::string& id) {
  BatchStore& m = impl_->store;
  if (!valid_id(id)) return make_error(ErrorCode::not_found, "no such batch", "id");
  auto gone = [&] { return make_error(ErrorCode::not_found, "no batch '" + id + "'", "id"); };
  std::optional<Result<fs::path>> moved;
  bool expired = false;
  {
    // A finished batch the runner does not hold goes at once, without loading its details.
    std::lock_guard lk(m.mu);
    if (m.removing.count(id)) return gone();
    expired = m.expired_locked(id, now_ns());
    const auto it = m.batches.find(id);
    const bool running = it != m.batches.end() && it->second->running;
    const bool finished =
        it != m.batches.end() ? it->second->finished() : m.finished_at.count(id) > 0;
    if (finished && !running) moved = m.detach_locked(id);
  }
  if (!moved) return m.remove_loaded(id);
  if (!*moved) return moved->error();
  m.discard(**moved);
  // An expired batch was already gone for GET: DELETE says so too.
  if (expired) return gone();
  return {};
}

std::size_t BatchManager::batches_pending() const {
  std::lock_guard lk(impl_->store.mu);
  return impl_->store.queue.size();
}

std::uint64_t BatchManager::disk_bytes() const {
  std::lock_guard lk(impl_->store.mu);
  return impl_->store.used_bytes;
}

}  // namespace terrell::service
