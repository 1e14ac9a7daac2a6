// Terrell service: the batches of a data folder (see batch_store.h).
#include "service/batch_store.h"

#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <utility>

#include "api/timings_json.h"
#include "service/batch_folder.h"
#include "service/batch_spec.h"
#include "service/file_io.h"

namespace terrell::service {

namespace fs = std::filesystem;
using json = nlohmann::json;           // read
using ojson = nlohmann::ordered_json;  // written (keys in a readable order)

std::shared_ptr<Batch> batch_from_spec(const std::string& id, const fs::path& dir,
                                       const std::string& spec_text) {
  BatchSpec spec = read_spec(spec_text, id);
  auto b = std::make_shared<Batch>();
  b->id = id;
  b->dir = dir;
  b->created_at_ns = spec.created_at_ns;
  b->owner = std::move(spec.owner);
  b->scene_builtin = spec.scene_builtin;
  b->scene_main_file = std::move(spec.scene_main_file);
  b->scene_files = std::move(spec.scene_files);
  b->requests = std::move(spec.requests);
  std::shared_ptr<const std::vector<std::uint8_t>> environment;
  for (api::RenderRequest& r : b->requests) {
    b->formats.push_back(r.image.format);
    api::BackgroundRequest& bg = r.background;
    if (bg.kind == pipeline::Background::Kind::environment) {
      if (!environment) {
        auto bytes = read_file(dir / kEnvironmentFile);
        if (!bytes) throw std::runtime_error(bytes.error().message);
        environment = std::make_shared<const std::vector<std::uint8_t>>(std::move(*bytes));
      }
      bg.environment = environment;
    }
  }
  b->frames.resize(b->requests.size());
  return b;
}

BatchStore::BatchStore(std::string dir, BatchLimits l)
    : data_dir(std::move(dir)), batches_dir(data_dir / "batches"), limits(l) {}

Result<std::shared_ptr<Batch>> BatchStore::load(const std::string& id, bool clean_temporaries) {
  const fs::path dir = batches_dir / id;
  const StateMarker marker = read_marker(dir);
  if (marker.kind == Marker::deleted) {
    return make_error(ErrorCode::not_found, "batch " + id + " is being removed");
  }
  auto spec_text = read_file_text(dir / "spec.json");
  if (!spec_text) return spec_text.error();
  std::shared_ptr<Batch> b;
  try {
    b = batch_from_spec(id, dir, *spec_text);
  } catch (const std::exception& e) {
    return make_error(ErrorCode::io, "batch " + id + ": unreadable spec.json: " + e.what());
  }
  if (marker.kind == Marker::cancelled) b->cancelled = true;
  if (marker.kind == Marker::failed) {
    b->failed = true;
    b->error = marker.reason;
  }
  std::set<std::string> present;
  std::error_code ec;
  for (fs::directory_iterator it(dir / "frames", ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (has_suffix(name, ".tmp")) {
      if (clean_temporaries) fs::remove(it->path(), ec);
      ec.clear();
      continue;
    }
    present.insert(name);
  }
  for (std::size_t n = 0; n < b->frames.size(); ++n) {
    if (!present.count(frame_name(n, b->formats[n]))) continue;
    FrameRecord& f = b->frames[n];
    f.done = true;
    ++b->frames_done;
    if (auto text = read_file_text(dir / "frames" / frame_json_name(n))) {
      try {
        const json j = json::parse(*text);
        f.timings = api::timings_from_json(j.at("timings"));
        if (j.contains("tiles")) f.tiles = api::tiles_from_json(j.at("tiles"));
        f.queue_ms = j.value("queue_ms", 0.0);
        f.time = j.value("time", 0.0);
        if (j.contains("proper_time")) f.proper_time = j.at("proper_time").get<double>();
      } catch (const std::exception&) {
        // Timings are informative; a damaged file leaves them at zero.
      }
    }
    b->totals += f.timings;
    b->tile_totals += f.tiles;
  }
  if (b->finished()) {
    b->requests.clear();
  } else {
    b->bytes = content_bytes(dir);
  }
  return b;
}

bool BatchStore::expired_locked(const std::string& id, std::int64_t now) const {
  if (limits.ttl_s <= 0) return false;
  auto it = finished_at.find(id);
  return it != finished_at.end() && now - it->second >= limits.ttl_s * 1000000000LL;
}

void BatchStore::sort_queue_locked() {
  std::stable_sort(queue.begin(), queue.end(), [](const auto& a, const auto& b) {
    return a->created_at_ns != b->created_at_ns ? a->created_at_ns < b->created_at_ns
                                                : a->id < b->id;
  });
}

Result<std::shared_ptr<Batch>> BatchStore::find(const std::string& id) {
  if (!valid_id(id)) return make_error(ErrorCode::not_found, "no such batch", "id");
  auto gone = [&] { return make_error(ErrorCode::not_found, "no batch '" + id + "'", "id"); };
  {
    std::lock_guard lk(mu);
    if (removing.count(id) || expired_locked(id, now_ns())) return gone();
    if (auto it = batches.find(id); it != batches.end()) return it->second;
  }
  std::error_code ec;
  if (!fs::is_directory(batches_dir / id, ec)) return gone();
  auto loaded = load(id, false);
  if (!loaded) {
    if (loaded.error().code == ErrorCode::not_found) return gone();
    return loaded.error();
  }
  std::lock_guard lk(mu);
  // A removal renames the folder under mu: one that ran while this loaded wins.
  if (removing.count(id) || !fs::is_directory(batches_dir / id, ec)) return gone();
  auto [it, inserted] = batches.emplace(id, *loaded);
  const std::shared_ptr<Batch>& b = it->second;
  if (inserted && started && !b->finished()) {
    // Marked done, but a frame is missing (lost by the disk): render it again.
    finished_at.erase(id);
    queue.push_back(b);
    sort_queue_locked();
    cv.notify_all();
  }
  return b;
}

Status BatchStore::scan(Scan& out) {
  std::error_code ec;
  for (fs::directory_iterator it(batches_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code ignored;
    if ((has_suffix(name, ".tmp") || has_suffix(name, ".del")) &&
        valid_id(name.substr(0, name.size() - 4))) {
      fs::remove_all(it->path(), ignored);
      continue;
    }
    if (!valid_id(name) || !it->is_directory(ignored)) continue;
    scan_one(name, it->path(), out);
  }
  if (ec) {
    return make_error(ErrorCode::io, "cannot list '" + batches_dir.string() + "': " + ec.message());
  }
  return {};
}

void BatchStore::scan_one(const std::string& id, const fs::path& dir, Scan& out) {
  const StateMarker marker = read_marker(dir);
  if (marker.kind == Marker::deleted) {  // deleted while it ran, then the server stopped
    std::error_code ignored;
    fs::remove_all(dir, ignored);
    return;
  }
  if (marker.kind != Marker::none) {
    out.finished_at.emplace(id, marker.mtime_ns);
    out.bytes += finished_bytes(dir, marker);
    return;
  }
  std::shared_ptr<Batch> b;
  {
    std::lock_guard lk(mu);
    if (auto known = batches.find(id); known != batches.end()) b = known->second;
  }
  if (!b) {
    auto loaded = load(id, true);
    if (!loaded) {
      std::cerr << "terrell: skipping batch " << id << ": " << loaded.error().message << "\n";
      out.bytes += folder_bytes(dir);
      return;
    }
    b = *loaded;
  }
  if (b->finished()) {
    // Done without a marker (stored by an older version, or a crash just before the marker):
    // write it now so the next start skips this batch; its TTL counts from now.
    const std::string text = marker_text("done", content_bytes(dir));
    if (auto st = write_file_atomic(dir / "state", text, true); !st) {
      std::cerr << "terrell: batch " << id << ": " << st.error().message << "\n";
    }
    out.finished_at.emplace(id, now_ns());
  }
  out.loaded.push_back(b);
  out.bytes += folder_bytes(dir);
}

bool BatchStore::over_quota_locked(std::uint64_t need) const {
  return limits.max_disk_bytes > 0 && used_bytes + reserved_bytes + need > limits.max_disk_bytes;
}

std::string BatchStore::quota_text_locked() const {
  return std::to_string(used_bytes + reserved_bytes) + " of " +
         std::to_string(limits.max_disk_bytes) + " bytes used";
}

Status BatchStore::check_free_space(std::uint64_t need) const {
  if (limits.min_free_bytes == 0) return {};
  struct statvfs v {};
  if (::statvfs(batches_dir.c_str(), &v) != 0 && ::statvfs(data_dir.c_str(), &v) != 0) return {};
  const std::uint64_t free = static_cast<std::uint64_t>(v.f_bavail) * v.f_frsize;
  if (free >= limits.min_free_bytes && free - limits.min_free_bytes >= need) return {};
  return make_error(ErrorCode::insufficient_storage,
                    "the data folder's file system has " + std::to_string(free) +
                        " bytes free; batches keep " + std::to_string(limits.min_free_bytes) +
                        " free and this one needs " + std::to_string(need));
}

Result<fs::path> BatchStore::move_away_locked(const std::string& id) {
  const fs::path dir = batches_dir / id;
  const fs::path del = batches_dir / (id + ".del");
  std::error_code ec;
  if (fs::exists(del, ec)) fs::remove_all(del, ec);  // a removal that did not finish
  if (::rename(dir.c_str(), del.c_str()) != 0) {
    const int e = errno;
    if (e == ENOENT) return fs::path();
    return io_error("cannot remove batch " + id, dir, e);
  }
  return del;
}

Result<fs::path> BatchStore::detach_locked(const std::string& id) {
  if (auto it = batches.find(id); it != batches.end()) {
    it->second->removed = true;
    queue.erase(std::remove(queue.begin(), queue.end(), it->second), queue.end());
    batches.erase(it);
  }
  finished_at.erase(id);
  return move_away_locked(id);
}

void BatchStore::discard(const fs::path& dir) {
  if (dir.empty()) return;
  const std::uint64_t bytes = folder_bytes(dir);
  std::error_code ec;
  // A write that was under way when the folder was renamed (an archive being built for a
  // reader) can still add a file while it is deleted: try again, briefly.
  for (int attempt = 0; attempt < 10; ++attempt) {
    ec.clear();
    fs::remove_all(dir, ec);
    std::error_code ignored;
    if (!ec || !fs::exists(dir, ignored)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::uint64_t left = 0;
  if (ec) {
    left = folder_bytes(dir);  // start() tries again
    std::cerr << "terrell: cannot remove '" << dir.string() << "': " << ec.message() << "\n";
  }
  std::lock_guard lk(mu);
  used_bytes -= std::min(used_bytes, bytes - std::min(bytes, left));
}

void BatchStore::expire_due() {
  if (limits.ttl_s <= 0) return;
  std::vector<fs::path> doomed;
  {
    std::lock_guard lk(mu);
    const auto now = std::chrono::steady_clock::now();
    if (now < next_expiry) return;
    next_expiry = now + expiry_interval();
    const std::int64_t wall = now_ns();
    std::vector<std::string> ids;
    for (const auto& entry : finished_at) {
      if (!expired_locked(entry.first, wall)) continue;
      auto it = batches.find(entry.first);
      if (it != batches.end() && it->second->running) continue;  // the runner still holds it
      ids.push_back(entry.first);
    }
    for (const std::string& id : ids) {
      auto moved = detach_locked(id);
      if (moved) doomed.push_back(*moved);  // else logged; it stays until the next start
    }
  }
  for (const fs::path& dir : doomed) discard(dir);
}

std::chrono::milliseconds BatchStore::expiry_interval() const {
  const std::int64_t quarter_ms = std::min<std::int64_t>(limits.ttl_s, 240) * 250;
  return std::chrono::milliseconds(std::max<std::int64_t>(quarter_ms, 50));
}

Status BatchStore::write_state(Batch& b, const std::string& text, bool sync) {
  std::lock_guard state_lock(b.state_mu);
  const fs::path path = b.dir / "state";
  const std::uint64_t old = file_bytes(path);
  if (auto st = write_file_atomic(path, text, sync); !st) return st;
  std::lock_guard lk(mu);
  used_bytes = used_bytes - std::min(used_bytes, old) + text.size();
  return {};
}

void BatchStore::mark_done(Batch& b) {
  // The frames' renames are made durable before the marker says they are all there.
  sync_dir(b.dir / "frames");
  std::uint64_t bytes = 0;
  {
    std::lock_guard lk(mu);
    bytes = b.bytes;
  }
  if (auto st = write_state(b, marker_text("done", bytes), true); !st) {
    // Without the marker a restart loads the batch and finds it done from its frames.
    std::cerr << "terrell: batch " << b.id << ": " << st.error().message << "\n";
  }
}

void BatchStore::mark_failed(const std::shared_ptr<Batch>& b, const std::string& reason) {
  {
    std::lock_guard lk(mu);
    if (b->removed) {  // deleted meanwhile: its folder goes when the runner lets go
      b->failed = true;
      return;
    }
  }
  std::uint64_t bytes = 0;
  {
    std::lock_guard lk(mu);
    bytes = b->bytes;
  }
  // Persisting is best effort: if the disk is gone the batch fails in memory anyway.
  if (auto st = write_state(*b, marker_text("failed: " + reason, bytes), false); !st) {
    std::cerr << "terrell: batch " << b->id << ": " << st.error().message << "\n";
  }
  std::lock_guard lk(mu);
  b->failed = true;
  b->error = reason;
  if (!b->removed) finished_at[b->id] = now_ns();
}

Status BatchStore::store_frame(Batch& b, std::size_t n, const RenderResult& r) {
  const std::string where = "batch " + b.id + ", frame " + std::to_string(n) + ": ";
  const api::ObserverRequest& observer = b.requests[n].observer;
  ojson j = {{"frame", n},
             {"time", observer.time},
             {"queue_ms", r.queue_ms},
             {"face_size", r.output.face_size},
             {"tessellation", r.output.tessellation},
             {"tiles", api::tiles_to_json(r.output.tiles)},
             {"timings", api::timings_to_json(r.output.timings)}};
  if (observer.proper_time) j["proper_time"] = *observer.proper_time;
  const std::string text = j.dump();
  const std::uint64_t need = text.size() + r.output.bytes.size();
  {
    std::lock_guard lk(mu);
    if (over_quota_locked(need)) {
      return make_error(ErrorCode::insufficient_storage,
                        where + "cannot write: the batch folders are over their quota (" +
                            quota_text_locked() + ", the frame needs " + std::to_string(need) +
                            ")");
    }
    used_bytes += need;
    b.bytes += need;
  }
  const fs::path frames = b.dir / "frames";
  std::uint64_t unwritten = need;
  Status st = write_file_atomic(frames / frame_json_name(n), text, false);
  if (st) {
    unwritten = r.output.bytes.size();
    st = write_file_atomic(frames / frame_name(n, b.formats[n]), r.output.bytes.data(),
                           r.output.bytes.size(), true);
    if (st) unwritten = 0;
  }
  if (unwritten > 0) {
    std::lock_guard lk(mu);
    used_bytes -= std::min(used_bytes, unwritten);
    b.bytes -= std::min(b.bytes, unwritten);
  }
  if (!st) return make_error(st.error().code, where + st.error().message);
  return {};
}

const std::vector<std::uint8_t>* BatchStore::environment_of(const api::BatchBody& body) {
  for (const api::RenderRequest& r : body.frames) {
    if (r.background.kind == pipeline::Background::Kind::environment && r.background.environment) {
      return r.background.environment.get();
    }
  }
  return nullptr;
}

std::uint64_t BatchStore::bytes_to_store(const api::BatchBody& body, const api::SceneSpec& scene,
                                         const std::string& spec_text) {
  std::uint64_t total = body.source_json.size() + spec_text.size();
  if (const auto* env = environment_of(body)) total += env->size();
  if (scene.kind == api::SceneSpec::Kind::files) {
    for (const auto& entry : scene.files) total += entry.second.size();
  }
  return total;
}

Status BatchStore::persist(const std::string& id, const api::BatchBody& body,
                           const api::SceneSpec& scene, const std::string& spec_text) {
  std::error_code ec;
  fs::create_directories(batches_dir, ec);
  if (ec) return make_error(ErrorCode::io, "cannot create the batch folder: " + ec.message());
  const fs::path tmp = batches_dir / (id + ".tmp");
  const fs::path dir = batches_dir / id;
  auto fail = [&](Error e) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    e.message = "cannot store the batch: " + e.message;
    return e;
  };
  for (const fs::path& d : {tmp, tmp / "scene", tmp / "frames"}) {
    if (!fs::create_directory(d, ec)) {
      return fail(make_error(ErrorCode::io,
                             "cannot create a folder: " + (ec ? ec.message() : "it exists")));
    }
  }
  if (auto st = write_file(tmp / "request.json", body.source_json, true); !st) {
    return fail(st.error());
  }
  if (const auto* env = environment_of(body)) {
    if (auto st = write_file(tmp / kEnvironmentFile, env->data(), env->size(), true); !st) {
      return fail(st.error());
    }
  }
  if (scene.kind == api::SceneSpec::Kind::files) {
    for (const auto& [key, bytes] : scene.files) {
      const fs::path p = tmp / "scene" / key;
      if (key.find('/') != std::string::npos) {
        fs::create_directories(p.parent_path(), ec);
        if (ec) return fail(make_error(ErrorCode::io, "cannot create a folder: " + ec.message()));
      }
      if (auto st = write_file(p, bytes.data(), bytes.size(), true); !st) return fail(st.error());
    }
  }
  if (auto st = write_file(tmp / "spec.json", spec_text, true); !st) return fail(st.error());
  fs::rename(tmp, dir, ec);
  if (ec) return fail(make_error(ErrorCode::io, "cannot rename its folder: " + ec.message()));
  return {};
}

Status BatchStore::remove_loaded(const std::string& id) {
  auto found = find(id);
  if (!found) return found.error();
  const std::shared_ptr<Batch> b = *found;
  std::optional<Result<fs::path>> moved;
  {
    std::lock_guard lk(mu);
    if (b->finished() && !b->running) moved = detach_locked(id);
  }
  if (!moved) {
    // Persisted first: if the server stops before the runner lets go, start() removes the
    // folder instead of resuming it.
    if (auto st = write_state(*b, "deleted\n", false); !st) {
      return make_error(ErrorCode::io, "cannot delete batch '" + id + "': " + st.error().message);
    }
    std::lock_guard lk(mu);
    b->cancelled = true;
    if (b->running) {
      b->removed = true;
      batches.erase(id);
      finished_at.erase(id);
      removing.insert(id);
    } else {
      moved = detach_locked(id);
    }
  }
  cv.notify_all();
  if (!moved) return {};
  if (!*moved) return moved->error();
  discard(**moved);
  return {};
}

}  // namespace terrell::service
