// Terrell service: batches of frames on disk. A batch is persisted in <data-dir>/batches/<id>/
// before POST returns: the request as received, the scene's files, and one file per finished
// frame (written to a temporary name and renamed, so a frame is either whole or absent). A
// runner thread renders the missing frames through the FrameRenderer; after a restart start()
// finds unfinished batches and finishes them, so no frame is lost and none is rendered twice
// into the archive.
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

#include "api/request_json.h"
#include "renderer/core/result.h"
#include "renderer/pipeline/renderer.h"
#include "service/frame_renderer.h"

namespace terrell::service {

enum class BatchState { queued, running, done, failed, cancelled };
const char* to_string(BatchState state);

struct BatchStatus {
  std::string id;
  BatchState state = BatchState::queued;
  std::size_t frames_done = 0;
  std::size_t frames_total = 0;
  pipeline::StageTimings totals;  // summed over finished frames, milliseconds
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
  // batch (its files), so the batch does not depend on the scene cache.
  Result<std::string> create(const api::BatchBody& body);
  Result<BatchStatus> status(const std::string& id) const;
  // A finished frame's bytes; not_found when the batch or frame does not exist or is not done.
  Result<std::vector<std::uint8_t>> frame(const std::string& id, std::size_t n,
                                          std::string* content_type) const;
  // A tar of every finished frame plus timings.json, written into the batch folder; returns
  // its path. Fails with not_found for an unknown id.
  Result<std::string> archive(const std::string& id);
  Status cancel(const std::string& id);
  std::size_t batches_pending() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace terrell::service
