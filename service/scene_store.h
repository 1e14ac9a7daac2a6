// Terrell service: loaded scenes, content-addressed. An id is "sha256:" + the SHA-256 of the
// scene's files (names and bytes, in name order), so the same upload gives the same id. An LRU
// keeps loaded scenes (and their files, for batches) within a memory budget. Thread-safe.
#pragma once

#include <cstddef>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "api/request_json.h"
#include "renderer/scene/loader.h"
#include "service/batch_manager.h"

namespace terrell::service {

struct StoredScene {
  std::string id;
  std::shared_ptr<const scene::Scene> scene;
  std::size_t bytes = 0;  // memory charged to the budget (decoded scene + its files)
  bool created = false;   // put(): false when the id was already stored
};

// "sha256:<hex>" over a FileSet.
std::string content_id(const scene::FileSet& files);
// Rough resident size of a loaded scene's data, bytes.
std::size_t scene_memory_bytes(const scene::Scene& scene);

inline constexpr const char* kBuiltinSceneKey = "builtin:box-room";

class SceneStore final : public SceneSource {
 public:
  SceneStore(std::size_t budget_bytes, scene::LoadLimits limits);

  // Loads and keeps a scene given as files (SceneSpec::Kind::files). A scene larger than the
  // whole budget is refused (limit_exceeded).
  Result<StoredScene> put(const api::SceneSpec& spec);
  Result<StoredScene> get(const std::string& id);
  bool erase(const std::string& id);
  std::size_t bytes() const;
  std::size_t count() const;
  std::size_t budget() const { return budget_; }
  const scene::LoadLimits& limits() const { return limits_; }

  // SceneSource: builtin -> the box room; id -> get(); files -> put() (kept, content-addressed).
  Result<std::shared_ptr<const scene::Scene>> load(const api::SceneSpec& spec,
                                                   std::string* key) override;
  Result<api::SceneSpec> files_for(const std::string& id) override;

 private:
  struct Entry {
    std::string id;
    std::shared_ptr<const scene::Scene> scene;
    std::shared_ptr<const scene::FileSet> files;
    std::string main_file;
    std::size_t bytes = 0;
  };
  void evict_locked();

  std::size_t budget_;
  scene::LoadLimits limits_;
  mutable std::mutex mutex_;
  std::list<Entry> lru_;  // front = most recently used
  std::map<std::string, std::list<Entry>::iterator> index_;
  std::size_t bytes_ = 0;
  std::shared_ptr<const scene::Scene> builtin_;
};

}  // namespace terrell::service
