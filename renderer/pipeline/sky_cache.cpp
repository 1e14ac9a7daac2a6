// Terrell pipeline: the sky cache's bookkeeping (see sky_cache.h).
#include "renderer/pipeline/sky_cache.h"

#include <algorithm>

#include "renderer/physics/sky_tiles.h"

namespace terrell::pipeline {

SkyLayout sky_layout(std::size_t budget_bytes, int bytes_per_texel, int max_edge) {
  SkyLayout l;
  const auto root_bytes = [&](int r) {
    return static_cast<std::size_t>(r) * static_cast<std::size_t>(r) *
           static_cast<std::size_t>(std::max(1, bytes_per_texel));
  };
  int root = kSkyRootEdge;
  while (root > max_edge || (root > 64 && root_bytes(root) > budget_bytes)) root /= 2;
  if (root < 64 || root_bytes(root) > budget_bytes) return l;
  const long long fit = static_cast<long long>(budget_bytes / root_bytes(root));
  const int per_edge = std::max(1, max_edge / root);
  l.root = root;
  l.cols = static_cast<int>(std::min<long long>(fit, per_edge));
  l.rows = static_cast<int>(std::min<long long>(fit / l.cols, per_edge));
  return l;
}

void SkyCache::set_layout(const SkyLayout& layout) {
  if (layout == layout_) return;
  layout_ = layout;
  clear();
}

void SkyCache::clear() {
  entries_.clear();
  keys_.clear();
  free_roots();
}

void SkyCache::free_roots() {
  free_.clear();
  for (int r = 0; r < layout_.cols * layout_.rows; ++r) free_[layout_.root].insert({r, 0, 0});
}

long long SkyCache::texels_held() const {
  long long n = 0;
  for (const auto& [id, e] : entries_) n += static_cast<long long>(e.block.edge) * e.block.edge;
  return n;
}

int SkyCache::key_id(const SkyKey& key) {
  for (const auto& [k, id] : keys_) {
    if (k == key) return id;
  }
  // Keys no held tile uses are forgotten (a moving eye makes a new key every frame).
  std::set<int> used;
  for (const auto& [id, e] : entries_) used.insert(id.key);
  std::erase_if(keys_, [&](const auto& k) { return used.count(k.second) == 0; });
  keys_.emplace_back(key, next_key_);
  return next_key_++;
}

std::optional<SkyCache::Block> SkyCache::allocate(int edge) {
  if (edge > layout_.root) return std::nullopt;
  auto& free = free_[edge];
  if (!free.empty()) {
    const auto [root, y, x] = *free.begin();
    free.erase(free.begin());
    return Block{root, x, y, edge};
  }
  auto parent = allocate(edge * 2);
  if (!parent) return std::nullopt;
  // Keep the lower-left quarter; the other three are free.
  free.insert({parent->root, parent->y, parent->x + edge});
  free.insert({parent->root, parent->y + edge, parent->x});
  free.insert({parent->root, parent->y + edge, parent->x + edge});
  return Block{parent->root, parent->x, parent->y, edge};
}

void SkyCache::release(const Block& b) {
  if (b.edge < layout_.root) {
    const int e2 = b.edge * 2;
    const int px = b.x - b.x % e2, py = b.y - b.y % e2;
    auto& free = free_[b.edge];
    std::vector<std::tuple<int, int, int>> siblings;
    for (int dy = 0; dy < e2; dy += b.edge) {
      for (int dx = 0; dx < e2; dx += b.edge) {
        if (px + dx != b.x || py + dy != b.y) siblings.emplace_back(b.root, py + dy, px + dx);
      }
    }
    if (std::all_of(siblings.begin(), siblings.end(),
                    [&](const auto& s) { return free.count(s) != 0; })) {
      for (const auto& s : siblings) free.erase(s);
      release(Block{b.root, px, py, e2});
      return;
    }
  }
  free_[b.edge].insert({b.root, b.y, b.x});
}

bool SkyCache::evict_one() {
  auto victim = entries_.end();
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    const Entry& e = it->second;
    if (e.last_use == frame_) continue;  // this frame's
    if (victim == entries_.end() ||
        std::tie(e.last_use, e.made) < std::tie(victim->second.last_use, victim->second.made)) {
      victim = it;
    }
  }
  if (victim == entries_.end()) return false;
  release(victim->second.block);
  entries_.erase(victim);
  ++evictions_;
  return true;
}

void SkyCache::place_tile(physics::AtlasTile& t, const Block& b, int texels) const {
  t.width = t.height = texels;
  t.x = (b.root % layout_.cols) * layout_.root + b.x;
  t.y = (b.root / layout_.cols) * layout_.root + b.y;
}

bool SkyCache::admit(const SkyKey& key) {
  for (const auto& [k, id] : keys_) {
    if (k == key) return true;
  }
  const auto seen = std::find(recent_.begin(), recent_.end(), key);
  if (seen != recent_.end()) {
    recent_.erase(seen);
    return true;
  }
  recent_.push_back(key);
  if (recent_.size() > kSkyRecentKeys) recent_.erase(recent_.begin());
  return false;
}

std::optional<SkyFrameTiles> SkyCache::acquire(const SkyKey& key, const physics::FaceAtlas& plan) {
  if (layout_.root == 0) return std::nullopt;
  long long area = 0;
  for (const physics::AtlasTile& t : plan.tiles) {
    const int slot = physics::sky_slot_of(t, plan.gutter);
    if (slot > layout_.root) return std::nullopt;
    area += static_cast<long long>(slot) * slot;
  }
  if (area > layout_.texels()) return std::nullopt;
  abandon();  // a frame acquired and never finished
  ++frame_;
  const int id = key_id(key);
  if (auto tiles = place(id, plan)) return tiles;
  return repack(id, plan);
}

bool SkyCache::serves(const Entry& e, int need_texels) {
  return !e.pending && e.texels >= need_texels && e.texels <= need_texels * kSkyReuseSlack + 1e-9;
}

// From an empty allocator, largest first, slots of powers of two fill the roots without gaps,
// so the plan fits (its area does). The held tiles the frame uses move; the rest are dropped.
std::optional<SkyFrameTiles> SkyCache::repack(int key, const physics::FaceAtlas& plan) {
  ++repacks_;
  SkyFrameTiles out;
  out.atlas = plan;
  out.repacked = true;
  const int g = plan.gutter;
  // The held tiles kept, at their own (possibly finer) slots while those fit with the rest;
  // else only those held at the slot the frame needs.
  std::vector<std::optional<Entry>> held(plan.tiles.size());
  for (int exact = 0; exact < 2; ++exact) {
    long long area = 0;
    for (std::size_t k = 0; k < plan.tiles.size(); ++k) {
      const physics::AtlasTile& t = plan.tiles[k];
      const int need = physics::sky_slot_of(t, g);
      const auto it = entries_.find(TileId{key, t.face, t.i, t.j});
      held[k].reset();
      if (it != entries_.end() && serves(it->second, t.width) &&
          (exact == 0 || it->second.block.edge == need)) {
        held[k] = it->second;
      }
      const long long e = held[k] ? held[k]->block.edge : need;
      area += e * e;
    }
    if (area <= layout_.texels()) break;
  }
  evictions_ +=
      static_cast<long long>(entries_.size()) -
      std::count_if(held.begin(), held.end(), [](const auto& e) { return e.has_value(); });
  std::erase_if(keys_, [&](const auto& k) { return k.second != key; });
  entries_.clear();
  free_roots();
  std::vector<std::size_t> order(plan.tiles.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  auto edge_of = [&](std::size_t k) {
    return held[k] ? held[k]->block.edge : physics::sky_slot_of(plan.tiles[k], g);
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return edge_of(a) > edge_of(b); });
  for (std::size_t k : order) {
    physics::AtlasTile& t = out.atlas.tiles[k];
    const std::optional<Block> b = allocate(edge_of(k));
    if (!b) {  // cannot happen (see above); an empty cache then, and no frame from it
      clear();
      return std::nullopt;
    }
    if (held[k]) {
      SkyMove m;
      m.from_x = (held[k]->block.root % layout_.cols) * layout_.root + held[k]->block.x;
      m.from_y = (held[k]->block.root / layout_.cols) * layout_.root + held[k]->block.y;
      place_tile(t, *b, held[k]->texels);
      m.to_x = t.x;
      m.to_y = t.y;
      m.edge = b->edge;
      out.moves.push_back(m);
      ++out.reused;
    } else {
      place_tile(t, *b, t.width);
      out.render.push_back(k);
    }
    // Pending (moved ones too) until the frame has copied and rendered them.
    entries_[TileId{key, t.face, t.i, t.j}] = Entry{*b, t.width, frame_, made_++, true};
  }
  std::sort(out.render.begin(), out.render.end());
  out.atlas.width = layout_.width();
  out.atlas.height = layout_.height();
  return out;
}

std::optional<SkyFrameTiles> SkyCache::place(int key, const physics::FaceAtlas& plan) {
  SkyFrameTiles out;
  out.atlas = plan;
  const int g = plan.gutter;
  std::vector<std::size_t> missing;
  for (std::size_t k = 0; k < out.atlas.tiles.size(); ++k) {
    physics::AtlasTile& t = out.atlas.tiles[k];
    const auto it = entries_.find(TileId{key, t.face, t.i, t.j});
    if (it != entries_.end()) {
      Entry& e = it->second;
      if (serves(e, t.width)) {
        e.last_use = frame_;
        place_tile(t, e.block, e.texels);
        ++out.reused;
        continue;
      }
      release(e.block);
      entries_.erase(it);
    }
    missing.push_back(k);
  }
  // Largest first (then in plan order): the buddy allocator packs them without gaps.
  std::stable_sort(missing.begin(), missing.end(), [&](std::size_t a, std::size_t b) {
    return out.atlas.tiles[a].width > out.atlas.tiles[b].width;
  });
  for (std::size_t k : missing) {
    physics::AtlasTile& t = out.atlas.tiles[k];
    const int need = physics::sky_slot_of(t, g);
    std::optional<Block> b;
    while (!(b = allocate(need))) {
      if (!evict_one()) {
        abandon();
        return std::nullopt;
      }
    }
    entries_[TileId{key, t.face, t.i, t.j}] = Entry{*b, t.width, frame_, made_++, true};
    place_tile(t, *b, t.width);
    out.render.push_back(k);
  }
  std::sort(out.render.begin(), out.render.end());
  out.atlas.width = layout_.width();
  out.atlas.height = layout_.height();
  return out;
}

void SkyCache::commit() {
  for (auto& [id, e] : entries_) e.pending = false;
}

void SkyCache::abandon() {
  for (auto it = entries_.begin(); it != entries_.end();) {
    if (it->second.pending) {
      release(it->second.block);
      it = entries_.erase(it);
    } else {
      ++it;
    }
  }
}

}  // namespace terrell::pipeline
