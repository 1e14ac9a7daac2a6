// Terrell service: content-addressed scene LRU (see scene_store.h).
#include "service/scene_store.h"

#include <openssl/evp.h>

#include <cstdio>

#include "renderer/scene/box_room.h"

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
  std::string id = "sha256:";
  char hex[3];
  for (unsigned int i = 0; i < len; ++i) {
    std::snprintf(hex, sizeof hex, "%02x", digest[i]);
    id += hex;
  }
  return id;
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

SceneStore::SceneStore(std::size_t budget_bytes, scene::LoadLimits limits)
    : budget_(budget_bytes),
      limits_(limits),
      builtin_(std::make_shared<const scene::Scene>(scene::make_box_room())) {}

void SceneStore::evict_locked() {
  while (bytes_ > budget_ && !lru_.empty()) {
    bytes_ -= lru_.back().bytes;
    index_.erase(lru_.back().id);
    lru_.pop_back();
  }
}

Result<StoredScene> SceneStore::put(const api::SceneSpec& spec) {
  if (spec.kind != api::SceneSpec::Kind::files || spec.files.empty()) {
    return make_error(ErrorCode::invalid_argument, "a scene upload needs its files", "scene");
  }
  const std::string id = content_id(spec.files);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = index_.find(id); it != index_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second);
      return StoredScene{id, it->second->scene, it->second->bytes, false};
    }
  }
  scene::LoadOptions lo;
  lo.main_file = spec.main_file;
  lo.limits = limits_;
  auto loaded = scene::load_gltf(spec.files, lo);  // outside the lock: loading can take a while
  if (!loaded) return loaded.error();
  Entry e;
  e.id = id;
  e.main_file = spec.main_file;
  auto files = std::make_shared<const scene::FileSet>(spec.files);
  std::size_t file_bytes = 0;
  for (const auto& [name, bytes] : *files) file_bytes += name.size() + bytes.size();
  e.scene = std::make_shared<const scene::Scene>(std::move(*loaded));
  e.files = std::move(files);
  e.bytes = scene_memory_bytes(*e.scene) + file_bytes;
  if (e.bytes > budget_) {
    return make_error(ErrorCode::limit_exceeded,
                      "the scene needs " + std::to_string(e.bytes) +
                          " bytes, over the scene cache budget of " + std::to_string(budget_) +
                          " bytes",
                      "scene");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = index_.find(id); it != index_.end()) {  // another thread stored it meanwhile
    lru_.splice(lru_.begin(), lru_, it->second);
    return StoredScene{id, it->second->scene, it->second->bytes, false};
  }
  lru_.push_front(std::move(e));
  index_[id] = lru_.begin();
  bytes_ += lru_.front().bytes;
  StoredScene out{id, lru_.front().scene, lru_.front().bytes, true};
  evict_locked();
  return out;
}

Result<StoredScene> SceneStore::get(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end()) {
    return make_error(ErrorCode::not_found,
                      "no scene with id '" + id + "' (it may have been evicted)", "scene.id");
  }
  lru_.splice(lru_.begin(), lru_, it->second);
  return StoredScene{id, it->second->scene, it->second->bytes, false};
}

bool SceneStore::erase(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end()) return false;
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
  switch (spec.kind) {
    case api::SceneSpec::Kind::builtin:
      if (key != nullptr) *key = kBuiltinSceneKey;
      return builtin_;
    case api::SceneSpec::Kind::id: {
      auto s = get(spec.id);
      if (!s) return s.error();
      if (key != nullptr) *key = s->id;
      return s->scene;
    }
    case api::SceneSpec::Kind::files: {
      auto s = put(spec);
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
