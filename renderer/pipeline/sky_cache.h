// Terrell pipeline: the sky cache's bookkeeping, GL-free. A render worker keeps the rest-frame
// sky tiles it has rendered (physics/sky_tiles.h: fixed grid tiles, power-of-two slots) in one
// texture and serves later frames from them. This class decides where each tile lives and which
// a frame must render: the texture is cut into square roots of kSkyRootEdge texels (fewer and
// smaller under a small byte budget), each a buddy allocator of power-of-two slots; a tile held
// for the frame's sky key with at least the texels the frame needs, and at most kSkyReuseSlack
// times as many, serves it; the rest get slots, evicting the least recently used tiles the
// frame does not need. Deterministic: the same sequence of frames places and evicts the same
// tiles. The GL side is FacePass::render_sky.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <tuple>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/physics/face_atlas.h"

namespace terrell::pipeline {

// What a sky tile's texels depend on besides its place and level: the scene upload, the eye,
// the colour the tiles are cleared to, the gutter. (Tiles are always stored as linear half
// floats, whatever the frame's work format, so frames with and without effects share them.)
struct SkyKey {
  std::uint64_t scene = 0;  // GpuScene::id
  glm::dvec3 position{0.0};
  glm::vec4 clear{0.0f};
  int gutter = 1;
  bool operator==(const SkyKey&) const = default;
};

// The largest root (and so the largest tile slot), texels an edge.
inline constexpr int kSkyRootEdge = 2048;
// A held tile serves a frame that needs up to this factor fewer texels an edge. Finer texels
// sampled bilinearly, without mipmaps, alias: at 2x (a power-of-two level) frames of a sweep
// lost up to 5 dB against the exact reference; 1.25x keeps them within a fraction of a dB of
// fresh frames (tests/gl/sky_reuse_test.cpp) while a slowly changing view still reuses.
inline constexpr double kSkyReuseSlack = 2.0;
// Keys seen once (admit()) that are remembered.
inline constexpr std::size_t kSkyRecentKeys = 32;

struct SkyLayout {
  int root = 0;            // root edge, texels (0: no cache)
  int cols = 0, rows = 0;  // roots across and up
  int width() const { return root * cols; }
  int height() const { return root * rows; }
  long long texels() const { return static_cast<long long>(width()) * height(); }
  bool operator==(const SkyLayout&) const = default;
};

// The layout a byte budget allows at `bytes_per_texel` (colour and depth) within textures of at
// most max_edge texels an edge: the largest root edge (<= kSkyRootEdge) of which one fits,
// then as many roots as fit. Root 0 when not even a 64-texel root fits.
SkyLayout sky_layout(std::size_t budget_bytes, int bytes_per_texel, int max_edge);

// A held tile moved when the cache repacks: its slot's texels at (from_x, from_y) of the old
// texture go to (to_x, to_y) of a new one.
struct SkyMove {
  int from_x = 0, from_y = 0, to_x = 0, to_y = 0, edge = 0;
};

// One frame's tiles as the cache holds them.
struct SkyFrameTiles {
  // The frame's plan with every tile placed in the sky texture (x, y: its slot's corner) at the
  // texel count it is held at (width, height: at least the plan's).
  physics::FaceAtlas atlas;
  std::vector<std::size_t> render;  // indices into atlas.tiles of the tiles to render now
  int reused = 0;                   // tiles served as held
  // When the held tiles fragment the texture so that the missing ones find no slot, the frame's
  // tiles are packed afresh (largest first: powers of two then fill the roots without gaps) into
  // a new texture: the held ones are copied there (`moves`) and every other tile is dropped.
  bool repacked = false;
  std::vector<SkyMove> moves;
};

class SkyCache {
 public:
  // Drops every tile when the layout changes.
  void set_layout(const SkyLayout& layout);

  // Whether a frame with this key should go through the cache: yes when tiles are held for it
  // or it was seen once before (among the last kSkyRecentKeys); a key seen for the first time is
  // remembered and refused, so a single frame at a place renders as without the cache (the grid's
  // whole tiles cost more than the fresh atlas) and a second frame there fills it.
  bool admit(const SkyKey& key);
  const SkyLayout& layout() const { return layout_; }

  // The frame's tiles (`plan`: physics::plan_sky_atlas's, unplaced) for `key`. Tiles given a
  // slot to render are pending until commit(); abandon() forgets them (the frame failed).
  // nullopt when the plan cannot fit the layout even alone (its slots' area exceeds it, or a
  // slot exceeds the root): render that frame without the cache.
  std::optional<SkyFrameTiles> acquire(const SkyKey& key, const physics::FaceAtlas& plan);
  void commit();
  void abandon();
  void clear();

  std::size_t tiles_held() const { return entries_.size(); }
  long long texels_held() const;
  long long evictions() const { return evictions_; }
  long long repacks() const { return repacks_; }

 private:
  struct Block {
    int root = 0, x = 0, y = 0, edge = 0;  // root-local texels
  };
  struct TileId {
    int key = 0, face = 0, i = 0, j = 0;
    auto operator<=>(const TileId&) const = default;
  };
  struct Entry {
    Block block;
    int texels = 0;              // the tile's edge (inside its gutter)
    std::uint64_t last_use = 0;  // frame number
    std::uint64_t made = 0;      // order of making (ties of last_use)
    bool pending = false;
  };

  std::optional<SkyFrameTiles> place(int key, const physics::FaceAtlas& plan);
  std::optional<SkyFrameTiles> repack(int key, const physics::FaceAtlas& plan);
  static bool serves(const Entry& e, int need_texels);
  int key_id(const SkyKey& key);
  void free_roots();  // every root one free block
  std::optional<Block> allocate(int edge);
  void release(const Block& b);
  bool evict_one();  // the least recently used tile not used by this frame; false: none
  void place_tile(physics::AtlasTile& t, const Block& b, int texels) const;

  SkyLayout layout_;
  std::vector<std::pair<SkyKey, int>> keys_;  // key -> id; ids of keys no tile uses are reused
  std::vector<SkyKey> recent_;                // admit(): keys seen once, oldest first
  int next_key_ = 0;
  std::map<TileId, Entry> entries_;
  std::map<int, std::set<std::tuple<int, int, int>>> free_;  // edge -> (root, y, x)
  std::uint64_t frame_ = 0, made_ = 0;
  long long evictions_ = 0, repacks_ = 0;
};

}  // namespace terrell::pipeline
