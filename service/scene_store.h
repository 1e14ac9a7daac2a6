// Terrell service: loaded scenes, content-addressed. An id is "sha256:" + the SHA-256 of the
// scene's files (names and bytes, in name order), so the same upload gives the same id. An LRU
// keeps loaded scenes (and their files, for batches) within a memory budget. Thread-safe.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "api/request_bodies.h"
#include "renderer/scene/loader.h"
#include "service/batch_manager.h"
#include "service/memory_budget.h"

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
  // `memory` (may be null): every load reserves what it decodes against it before decoding,
  // and every loaded scene holds its bytes there for as long as anything uses it (the store or
  // a render in flight). At most `max_concurrent_loads` scenes are loaded at once; the others
  // wait for a slot until their deadline.
  SceneStore(std::size_t budget_bytes, scene::LoadLimits limits, MemoryBudget* memory = nullptr,
             int max_concurrent_loads = 2);

  // Loads and keeps a scene given as files (SceneSpec::Kind::files). A scene larger than the
  // whole budget is refused (limit_exceeded); `stop` ends the wait for a load slot and the
  // load itself (deadline_exceeded).
  //
  // Every stored scene has owners: the principals (bearer_tokens.h; "" when the service has no
  // tokens) that put it. Identical uploads share one copy, and each uploader becomes an owner
  // (`created` is true for an owner that was not one yet). get() and erase() see only the
  // scenes `owner` owns (not_found otherwise, as for an unknown id); erase() takes the owner
  // off, and the scene goes when its last owner does.
  Result<StoredScene> put(const api::SceneSpec& spec, const StopToken& stop = {},
                          const std::string& owner = {});
  Result<StoredScene> get(const std::string& id, const std::string& owner = {});
  bool erase(const std::string& id, const std::string& owner = {});
  // The scenes `owner` owns, most recently used first, at most `limit` (their order of use is
  // left as it was).
  std::vector<StoredScene> list(const std::string& owner, std::size_t limit) const;
  std::size_t bytes() const;
  std::size_t count() const;
  std::size_t budget() const { return budget_; }
  const scene::LoadLimits& limits() const { return limits_; }

  // SceneSource: builtin -> the box room; id -> get(); files -> put() (kept, content-addressed).
  Result<std::shared_ptr<const scene::Scene>> load(const api::SceneSpec& spec,
                                                   std::string* key) override;
  // load() within a request's deadline, for `owner` (a scene id must be one it owns; files
  // make it an owner).
  Result<std::shared_ptr<const scene::Scene>> load(const api::SceneSpec& spec, std::string* key,
                                                   const StopToken& stop,
                                                   const std::string& owner = {});
  // Loads running now (tests and /metrics).
  int loads_running() const;
  Result<api::SceneSpec> files_for(const std::string& id) override;

 private:
  struct Entry {
    std::string id;
    std::shared_ptr<const scene::Scene> scene;
    std::shared_ptr<const scene::FileSet> files;
    std::string main_file;
    std::size_t bytes = 0;
    std::set<std::string> owners;
  };
  void evict_locked();
  // The entry made most recently used, with `owner` among its owners (mutex_ held).
  StoredScene claim_locked(std::list<Entry>::iterator it, const std::string& owner);
  // reserve() against the service's budget; when it cannot hold the bytes now, the store lets
  // go of its least recently used scenes (freed once no render holds them) and tries again.
  Result<MemoryBudget::Reservation> reserve_evicting(std::size_t bytes, const std::string& what);
  Status grow_evicting(MemoryBudget::Reservation& r, std::size_t more, const std::string& what);
  Result<StoredScene> load_files(const api::SceneSpec& spec, const std::string& id,
                                 const StopToken& stop, const std::string& owner);

  std::size_t budget_;
  scene::LoadLimits limits_;
  MemoryBudget* memory_;
  const int max_loads_;
  mutable std::mutex load_mutex_;
  std::condition_variable load_cv_;
  int loads_ = 0;  // loads running now
  mutable std::mutex mutex_;
  std::list<Entry> lru_;  // front = most recently used
  std::map<std::string, std::list<Entry>::iterator> index_;
  std::size_t bytes_ = 0;
  std::shared_ptr<const scene::Scene> builtin_;
};

}  // namespace terrell::service
