// Terrell service: batches of frames on disk. A batch is persisted in <data-dir>/batches/<id>/
// before POST returns: the request as received, the scene's files, and one file per finished
// frame (written to a temporary name and renamed, so a frame is either whole or absent). A
// runner thread renders the missing frames through the FrameRenderer; after a restart start()
// finds unfinished batches and finishes them, so no frame is lost and none is rendered twice
// into the archive.
//
// The folder is bounded: finished batches expire after BatchLimits::ttl_s, DELETE removes a
// batch's files, and a quota (max_disk_bytes, min_free_bytes) refuses new batches and fails a
// running one at the frame that would pass it. start() reads only a tiny state marker per
// finished batch; its details are loaded on first access.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "api/request_bodies.h"
#include "renderer/core/result.h"
#include "renderer/pipeline/renderer.h"
#include "service/body_part.h"
#include "service/frame_renderer.h"

namespace terrell::service {

enum class BatchState { queued, running, done, failed, cancelled };
const char* to_string(BatchState state);

struct BatchStatus {
  std::string id;
  std::string owner;  // the principal that made it ("" without tokens)
  BatchState state = BatchState::queued;
  std::size_t frames_done = 0;
  std::size_t frames_total = 0;
  pipeline::StageTimings totals;  // summed over finished frames, milliseconds
  pipeline::TileCounts tiles;     // summed over finished frames
  std::string error;              // when failed
};

// Loads a batch's scene from its persisted files (the store shares loaded scenes).
class SceneSource {
 public:
  virtual ~SceneSource() = default;
  // The scene for a spec: the built-in room, a stored id, or files.
  virtual Result<std::shared_ptr<const scene::Scene>> load(const api::SceneSpec& spec,
                                                           std::string* key) = 0;
  // The files of a stored scene id (Kind::files), so a batch can keep its own copy.
  virtual Result<api::SceneSpec> files_for(const std::string& id) = 0;
};

struct BatchLimits {
  std::size_t max_batches_queued = 64;  // batches not yet done
  // A finished (done, failed or cancelled) batch's folder is removed this long after it
  // finished; 0 keeps finished batches forever.
  std::int64_t ttl_s = 24 * 3600;
  // Bytes the batch folders may hold (the sizes of their files); 0 = no quota. A fixed 10 GiB
  // rather than a fraction of the file system: the data folder often shares its file system
  // with other things, and a limit that does not move with the disk is easier to plan for.
  std::uint64_t max_disk_bytes = 10ull << 30;
  // A new batch is refused when its file system has less free space than this (plus the
  // batch's own bytes), so the server never fills the disk it shares; 0 = no reserve.
  std::uint64_t min_free_bytes = 256ull << 20;
};

class BatchManager {
 public:
  BatchManager(std::string data_dir, FrameRenderer& renderer, SceneSource& scenes,
               BatchLimits limits = {});
  ~BatchManager();  // stop()

  // Creates the data folder if needed, checks it is writable, resumes unfinished batches and
  // starts the runner. A data folder that cannot be used is an error (single frames still work).
  Status start();
  // Stops the runner after the frame in progress; unfinished batches stay on disk.
  void stop();

  // Persists the batch and queues it; returns its id. A scene given by id is copied into the
  // batch (its files), so the batch does not depend on the scene cache. `owner` is kept with
  // it (BatchStatus::owner): the service shows a batch only to the principal that made it.
  Result<std::string> create(const api::BatchBody& body, const std::string& owner = {});
  Result<BatchStatus> status(const std::string& id) const;
  // The batches `owner` made that are still kept (queued, running, or finished and not yet
  // expired), newest first, at most `limit` of them. Finished batches not yet in memory are
  // loaded (the disk quota bounds how many there are).
  std::vector<BatchStatus> list(const std::string& owner, std::size_t limit) const;
  // A finished frame's bytes; not_found when the batch or frame does not exist or is not done.
  Result<std::vector<std::uint8_t>> frame(const std::string& id, std::size_t n,
                                          std::string* content_type) const;
  // A tar of every finished frame plus timings.json, as body parts streamed from the frames on
  // disk (nothing is written: a full disk cannot stop it). Fails with not_found for an unknown
  // id.
  Result<std::vector<BodyPart>> archive(const std::string& id);
  // Stops a queued or running batch; it stays on disk (cancelled) until it expires.
  Status cancel(const std::string& id);
  // DELETE: removes the batch and its files. A finished or queued batch's folder is removed
  // now; a running one is cancelled and its folder removed as soon as the runner lets go of it
  // (after the frame in progress). Either way the id is not_found from the moment this returns.
  Status remove(const std::string& id);
  std::size_t batches_pending() const;
  // Bytes the batch folders hold now, as counted for the quota.
  std::uint64_t disk_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace terrell::service
