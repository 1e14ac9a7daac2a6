// Terrell service: content-addressed scene LRU (see scene_store.h).
#include "service/scene_store.h"

#include <openssl/evp.h>

#include <algorithm>

#include "renderer/scene/box_room.h"
#include "service/hex.h"

namespace terrell::service {

std::string content_id(const scene::FileSet& files) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  auto put_u64 = [&](std::uint64_t v) {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    EVP_DigestUpdate(ctx, b, sizeof b);
  };
  for (const auto& [name, bytes] : files) {  // std::map: name order
    put_u64(name.size());
    EVP_DigestUpdate(ctx, name.data(), name.size());
    put_u64(bytes.size());
    if (!bytes.empty()) EVP_DigestUpdate(ctx, bytes.data(), bytes.size());
  }
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, digest, &len);
  EVP_MD_CTX_free(ctx);
  return "sha256:" + to_hex(digest, len);
}

std::size_t scene_memory_bytes(const scene::Scene& s) {
  std::size_t n = sizeof(scene::Scene);
  for (const auto& im : s.images) n += im.rgba8.size();
  for (const auto& m : s.meshes) {
    for (const auto& p : m.primitives) {
      n += p.positions.size() * sizeof(glm::vec3) + p.normals.size() * sizeof(glm::vec3) +
           p.tangents.size() * sizeof(glm::vec4) + p.texcoords0.size() * sizeof(glm::vec2) +
           p.texcoords1.size() * sizeof(glm::vec2) + p.colors0.size() * sizeof(glm::vec4) +
           p.indices.size() * sizeof(std::uint32_t);
    }
  }
  n += s.instances.size() * sizeof(scene::Instance) + s.materials.size() * sizeof(scene::Material);
  return n;
}

SceneStore::SceneStore(std::size_t budget_bytes, scene::LoadLimits limits, MemoryBudget* memory,
                       int max_concurrent_loads)
    : budget_(budget_bytes),
      limits_(limits),
      memory_(memory),
      max_loads_(std::max(1, max_concurrent_loads)),
      builtin_(std::make_shared<const scene::Scene>(scene::make_box_room())) {}

Status SceneStore::grow_evicting(MemoryBudget::Reservation& r, std::size_t more,
                                 const std::string& what) {
  for (;;) {
    auto st = r.grow(more, what);
    if (st || st.error().code != ErrorCode::overloaded) return st;
    std::lock_guard<std::mutex> lock(mutex_);
    if (lru_.empty()) return st;
    bytes_ -= lru_.back().bytes;
    index_.erase(lru_.back().id);
    lru_.pop_back();
  }
}

Result<MemoryBudget::Reservation> SceneStore::reserve_evicting(std::size_t bytes,
                                                               const std::string& what) {
  MemoryBudget::Reservation r = memory_->empty();
  if (auto st = grow_evicting(r, bytes, what); !st) return st.error();
  return r;
}

int SceneStore::loads_running() const {
  std::lock_guard<std::mutex> lock(load_mutex_);
  return loads_;
}

void SceneStore::evict_locked() {
  while (bytes_ > budget_ && !lru_.empty()) {
    bytes_ -= lru_.back().bytes;
    index_.erase(lru_.back().id);
    lru_.pop_back();
  }
}

Result<StoredScene> SceneStore::put(const api::SceneSpec& spec, const StopToken& stop,
                                    const std::string& owner) {
  if (spec.kind != api::SceneSpec::Kind::files || spec.files.empty()) {
    return make_error(ErrorCode::invalid_argument, "a scene upload needs its files", "scene");
  }
  const std::string id = content_id(spec.files);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = index_.find(id); it != index_.end()) return claim_locked(it->second, owner);
  }
  // A slot among the loads running at once, waited for until the deadline.
  {
    std::unique_lock<std::mutex> lock(load_mutex_);
    const auto free_or_stopped = [&] {
      return loads_ < max_loads_ || (stop.flag != nullptr && stop.flag->load());
    };
    bool got = true;
    if (stop.deadline == StopToken::Clock::time_point::max()) {
      load_cv_.wait(lock, free_or_stopped);  // no deadline (batches): wait for a slot
    } else {
      got = load_cv_.wait_until(lock, stop.deadline, free_or_stopped);
    }
    if (!got || loads_ >= max_loads_) {
      return make_error(ErrorCode::deadline_exceeded,
                        "the request's deadline passed while it waited for one of the " +
                            std::to_string(max_loads_) + " scene-load slots");
    }
    ++loads_;
  }
  struct Slot {
    SceneStore& s;
    ~Slot() {
      {
        std::lock_guard<std::mutex> lock(s.load_mutex_);
        --s.loads_;
      }
      s.load_cv_.notify_one();
    }
  } slot{*this};
  return load_files(spec, id, stop, owner);
}

namespace {

// A loaded scene with its files and the memory both hold against the service's budget; the
// store and the renders in flight share it through aliasing pointers, so the bytes stay
// reserved exactly as long as either uses them.
struct HeldScene {
  scene::Scene scene;
  scene::FileSet files;
  MemoryBudget::Reservation memory;
};

}  // namespace

Result<StoredScene> SceneStore::load_files(const api::SceneSpec& spec, const std::string& id,
                                           const StopToken& stop, const std::string& owner) {
  // While it loads, the scene's files are held a second time (tinygltf's model copies every
  // buffer and image it reads), and each image's decoding is reserved as it comes.
  std::size_t file_bytes = 0;
  for (const auto& [name, bytes] : spec.files) file_bytes += name.size() + bytes.size();
  MemoryBudget::Reservation decode;
  if (memory_ != nullptr) {
    auto r = reserve_evicting(file_bytes, "loading the scene");
    if (!r) return r.error();
    decode = std::move(*r);
  }
  scene::LoadOptions lo;
  lo.main_file = spec.main_file;
  lo.limits = limits_;
  lo.stop = stop;
  if (memory_ != nullptr) {
    lo.reserve_decoded = [this, &decode](std::uint64_t bytes) {
      return grow_evicting(decode, static_cast<std::size_t>(bytes),
                           "decoding the scene's textures");
    };
  }
  auto loaded = scene::load_gltf(spec.files, lo);  // outside the lock: loading can take a while
  if (!loaded) return loaded.error();
  auto held = std::make_shared<HeldScene>();
  held->scene = std::move(*loaded);
  const std::size_t bytes = scene_memory_bytes(held->scene) + file_bytes;
  if (bytes > budget_) {
    return make_error(ErrorCode::limit_exceeded,
                      "the scene needs " + std::to_string(bytes) +
                          " bytes, over the scene cache budget of " + std::to_string(budget_) +
                          " bytes",
                      "scene");
  }
  if (memory_ != nullptr) {
    decode.release();  // the model and the decoders' buffers are gone
    auto r = reserve_evicting(bytes, "keeping the loaded scene");
    if (!r) return r.error();
    held->memory = std::move(*r);
  }
  held->files = spec.files;  // reserved just above
  Entry e;
  e.id = id;
  e.main_file = spec.main_file;
  e.scene = std::shared_ptr<const scene::Scene>(held, &held->scene);
  e.files = std::shared_ptr<const scene::FileSet>(held, &held->files);
  e.bytes = bytes;
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = index_.find(id); it != index_.end()) {  // another thread stored it meanwhile
    return claim_locked(it->second, owner);
  }
  lru_.push_front(std::move(e));
  index_[id] = lru_.begin();
  bytes_ += lru_.front().bytes;
  StoredScene out = claim_locked(lru_.begin(), owner);
  evict_locked();
  return out;
}

StoredScene SceneStore::claim_locked(std::list<Entry>::iterator it, const std::string& owner) {
  lru_.splice(lru_.begin(), lru_, it);
  const bool created = it->owners.insert(owner).second;
  return StoredScene{it->id, it->scene, it->bytes, created};
}

Result<StoredScene> SceneStore::get(const std::string& id, const std::string& owner) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end() || it->second->owners.count(owner) == 0) {
    return make_error(ErrorCode::not_found,
                      "no scene with id '" + id + "' (it may have been evicted)", "scene.id");
  }
  lru_.splice(lru_.begin(), lru_, it->second);
  return StoredScene{id, it->second->scene, it->second->bytes, false};
}

std::vector<StoredScene> SceneStore::list(const std::string& owner, std::size_t limit) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<StoredScene> out;
  for (const Entry& e : lru_) {
    if (out.size() >= limit) break;
    if (e.owners.count(owner) != 0) out.push_back(StoredScene{e.id, e.scene, e.bytes, false});
  }
  return out;
}

bool SceneStore::erase(const std::string& id, const std::string& owner) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end() || it->second->owners.erase(owner) == 0) return false;
  if (!it->second->owners.empty()) return true;
  bytes_ -= it->second->bytes;
  lru_.erase(it->second);
  index_.erase(it);
  return true;
}

std::size_t SceneStore::bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_;
}

std::size_t SceneStore::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lru_.size();
}

Result<std::shared_ptr<const scene::Scene>> SceneStore::load(const api::SceneSpec& spec,
                                                             std::string* key) {
  return load(spec, key, StopToken{});
}

Result<std::shared_ptr<const scene::Scene>> SceneStore::load(const api::SceneSpec& spec,
                                                             std::string* key,
                                                             const StopToken& stop,
                                                             const std::string& owner) {
  switch (spec.kind) {
    case api::SceneSpec::Kind::builtin:
      if (key != nullptr) *key = kBuiltinSceneKey;
      return builtin_;
    case api::SceneSpec::Kind::id: {
      auto s = get(spec.id, owner);
      if (!s) return s.error();
      if (key != nullptr) *key = s->id;
      return s->scene;
    }
    case api::SceneSpec::Kind::files: {
      auto s = put(spec, stop, owner);
      if (!s) return s.error();
      if (key != nullptr) *key = s->id;
      return s->scene;
    }
  }
  return make_error(ErrorCode::internal, "unknown scene kind");
}

Result<api::SceneSpec> SceneStore::files_for(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end())
    return make_error(ErrorCode::not_found, "no scene with id '" + id + "'", "scene.id");
  api::SceneSpec spec;
  spec.kind = api::SceneSpec::Kind::files;
  spec.files = *it->second->files;
  spec.main_file = it->second->main_file;
  return spec;
}

}  // namespace terrell::service
