// Terrell service: the batches of a data folder (batch_folder.h), in memory and on disk: loading
// a batch folder (on first access for a finished batch), the start-up scan, the queue, the disk
// quota, state markers, the frames' files, removal and expiry. BatchManager (the public
// interface) and BatchRunner (the thread that renders) share it under its mutex.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/render_request.h"
#include "api/request_bodies.h"
#include "renderer/core/result.h"
#include "service/batch_manager.h"
#include "service/frame_renderer.h"

namespace terrell::service {

struct FrameRecord {
  bool done = false;
  pipeline::StageTimings timings;
  pipeline::TileCounts tiles;
  double queue_ms = 0.0;
  double time = 0.0;                  // the observer's world time
  std::optional<double> proper_time;  // a timed path's frame: the observer's proper time
};

// One batch in memory. Everything but state_mu and the immutable fields (id, dir,
// created_at_ns, owner, formats, requests, scene_*) is guarded by BatchStore::mu.
struct Batch {
  std::string id;
  std::filesystem::path dir;
  std::int64_t created_at_ns = 0;
  std::string owner;                         // the principal that made it
  std::vector<api::ImageFormat> formats;     // per frame
  std::vector<api::RenderRequest> requests;  // per frame; empty once the batch is finished
  bool scene_builtin = true;
  std::string scene_main_file;
  std::vector<std::string> scene_files;  // keys under scene/

  std::vector<FrameRecord> frames;
  std::size_t frames_done = 0;
  pipeline::StageTimings totals;
  pipeline::TileCounts tile_totals;
  bool cancelled = false;
  bool failed = false;
  bool running = false;
  bool removed = false;     // deleted while the runner held it: the runner removes the folder
  std::uint64_t bytes = 0;  // what its marker counts (see content_bytes); kept while unfinished
  std::string error;

  std::mutex state_mu;  // one state marker write at a time (they share "state.tmp")

  bool finished() const { return cancelled || failed || frames_done == frames.size(); }
};

// Builds a Batch from its spec.json (batch_spec.h; throws on a malformed spec). An environment
// background's bytes are read from the folder, once for all frames.
std::shared_ptr<Batch> batch_from_spec(const std::string& id, const std::filesystem::path& dir,
                                       const std::string& spec_text);

// Stage timings as the frame files and the archive's timings.json keep them, and their sum.

// The batches under <data-dir>/batches. Its members are guarded by mu but the folders' paths and
// the limits, which do not change.
struct BatchStore {
  BatchStore(std::string dir, BatchLimits l);

  std::filesystem::path data_dir;
  std::filesystem::path batches_dir;
  BatchLimits limits;

  mutable std::mutex mu;
  std::condition_variable cv;                             // queue changes, stop, cancel
  std::map<std::string, std::shared_ptr<Batch>> batches;  // loaded so far
  std::deque<std::shared_ptr<Batch>> queue;               // unfinished, in creation order
  // Every finished batch on disk, loaded or not, and when it finished (ns since the epoch,
  // from its state marker's mtime): what the expiry pass walks without loading anything.
  std::map<std::string, std::int64_t> finished_at;
  // Deleted while the runner held them: not_found already, removed when the runner lets go.
  std::set<std::string> removing;
  std::size_t reserved = 0;          // create() calls past the limit check, not yet queued
  std::uint64_t used_bytes = 0;      // files under batches/: counted at start, then tracked
  std::uint64_t reserved_bytes = 0;  // being written by create() and archive()
  bool started = false;  // start() has listed the folder (lazily found unfinished ones queue)
  bool stopping = false;
  std::chrono::steady_clock::time_point next_expiry{};  // the runner's next expiry pass

  // ---- loading ----

  // Reads a batch folder: spec, state marker, finished frames and their timings.
  Result<std::shared_ptr<Batch>> load(const std::string& id, bool clean_temporaries);

  // True when the finished batch `id` is past its TTL (mu held). The runner removes it on its
  // next expiry pass; until then it already answers not_found.
  bool expired_locked(const std::string& id, std::int64_t now) const;

  // Orders the queue by creation time, then id (mu held).
  void sort_queue_locked();

  // The batch with this id: from memory, else from disk (finished batches are loaded here, on
  // first access, not at start). Ids are checked before they touch the file system.
  Result<std::shared_ptr<Batch>> find(const std::string& id);

  // ---- start-up ----

  struct Scan {
    std::vector<std::shared_ptr<Batch>> loaded;       // unfinished ones among them are queued
    std::map<std::string, std::int64_t> finished_at;  // finished batches, not loaded
    std::uint64_t bytes = 0;
  };

  // Lists the batch folders. A finished batch costs a stat and a read of its state marker (no
  // spec is parsed); an unfinished one is loaded, to be resumed. Finishes what a crash left:
  // a create() or a removal that did not complete.
  Status scan(Scan& out);

  // One batch folder of the scan.
  void scan_one(const std::string& id, const std::filesystem::path& dir, Scan& out);

  // ---- the quota ----

  // True when `need` more bytes would pass max_disk_bytes (mu held).
  bool over_quota_locked(std::uint64_t need) const;

  // "<used> of <max> bytes used", for the quota's errors (mu held).
  std::string quota_text_locked() const;

  // The file system keeps min_free_bytes free after `need` more bytes. When it cannot be asked
  // (the folder does not exist yet), the writes themselves report a full disk.
  Status check_free_space(std::uint64_t need) const;

  // ---- removal and expiry ----

  // Renames the batch folder to "<id>.del" (mu held, so find() never sees it half gone); an
  // empty path when it is already gone.
  Result<std::filesystem::path> move_away_locked(const std::string& id);

  // Takes a batch the runner does not hold out of the manager (mu held); the caller deletes
  // the returned folder with discard(), outside the lock.
  Result<std::filesystem::path> detach_locked(const std::string& id);

  // Deletes a folder that move_away_locked() renamed and gives its bytes back to the quota.
  void discard(const std::filesystem::path& dir);

  // The expiry pass, at most once per interval: removes finished batches past their TTL. The
  // runner calls it between batches, between frames and on a timer in its wait, so it needs
  // no thread of its own; the first pass runs right after start().
  void expire_due();

  // A quarter of the TTL, within [50 ms, 1 min]: find() already answers not_found for an
  // expired batch, so the interval only bounds how long its bytes stay on disk.
  std::chrono::milliseconds expiry_interval() const;

  // ---- state changes and frames ----

  // Writes the state marker and counts its bytes.
  Status write_state(Batch& b, const std::string& text, bool sync);

  // The batch's last frame is stored: its "done" marker, after the frames' renames are durable.
  void mark_done(Batch& b);

  // Fails the batch with `reason`; the marker is written best effort, and not at all for a
  // batch deleted meanwhile.
  void mark_failed(const std::shared_ptr<Batch>& b, const std::string& reason);

  // Writes frame n if it fits the quota: timings first, then the image (a present image always
  // has its timings). Errors name the batch and frame, not the files' paths.
  Status store_frame(Batch& b, std::size_t n, const RenderResult& r);

  // ---- create ----

  // Every frame of a batch shares the one environment background, stored once.
  static const std::vector<std::uint8_t>* environment_of(const api::BatchBody& body);

  // The bytes persist() writes: known before anything is written, for the quota.
  static std::uint64_t bytes_to_store(const api::BatchBody& body, const api::SceneSpec& scene,
                                      const std::string& spec_text);

  // Writes the batch folder under "<id>.tmp" and renames it.
  Status persist(const std::string& id, const api::BatchBody& body, const api::SceneSpec& scene,
                 const std::string& spec_text);

  // ---- delete ----

  // DELETE of a batch that is (or may be) unfinished: cancelled and removed, now if the runner
  // does not hold it, else when the runner lets go of it.
  Status remove_loaded(const std::string& id);
};

}  // namespace terrell::service
