// Terrell service: the scene store's bounds without a server: loads at once (slots waited for
// until the deadline) and the memory budget reserved before decoding, given back afterwards.
#include "service/scene_store.h"

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "api/request_bodies.h"
#include "tests/e2e/e2e_support.h"

namespace terrell::service {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// A one-triangle scene as files; with `texture_size` > 0 its texture decodes to
// texture_size^2 RGBA8. `salt` makes distinct scenes.
api::SceneSpec scene_spec(std::uint32_t texture_size, int salt) {
  json g = testing::inline_triangle_gltf();
  g["asset"]["generator"] = std::to_string(salt);
  if (texture_size > 0) testing::add_texture_bomb(g, texture_size, salt);
  const std::string text = g.dump();
  api::SceneSpec spec;
  spec.kind = api::SceneSpec::Kind::files;
  spec.main_file = "scene.gltf";
  spec.files[spec.main_file] = std::vector<std::uint8_t>(text.begin(), text.end());
  return spec;
}

// With one load slot, a load that starts while another decodes waits for the slot until its
// deadline and then fails with deadline_exceeded; once the slot is free, loads go through.
TEST(SceneStore, LoadsBeyondTheSlotsWaitUntilTheirDeadline) {
  SceneStore store(1u << 30, {}, nullptr, 1);
  Result<StoredScene> first = make_error(ErrorCode::internal, "not run");
  std::thread slow([&] { first = store.put(scene_spec(8192, 1)); });  // decodes 256 MiB
  const auto t0 = Clock::now();
  while (store.loads_running() == 0 && Clock::now() - t0 < std::chrono::seconds(10)) {
    std::this_thread::yield();
  }
  ASSERT_EQ(store.loads_running(), 1);
  const auto t1 = Clock::now();
  auto waited = store.put(scene_spec(0, 2), StopToken{t1 + std::chrono::milliseconds(50), nullptr});
  const double waited_s = std::chrono::duration<double>(Clock::now() - t1).count();
  slow.join();
  ASSERT_TRUE(first.has_value()) << first.error().message;
  ASSERT_FALSE(waited.has_value());
  EXPECT_EQ(waited.error().code, ErrorCode::deadline_exceeded);
  EXPECT_NE(waited.error().message.find("scene-load slots"), std::string::npos);
  EXPECT_GE(waited_s, 0.045);
  EXPECT_EQ(store.loads_running(), 0);
  EXPECT_TRUE(
      store.put(scene_spec(0, 2), StopToken{Clock::now() + std::chrono::seconds(5), nullptr}));
}

// Decoding is reserved before it runs: a texture that decodes to 64 MiB (2 x 64 MiB + 16 MiB
// reserved) is refused by a 100 MiB budget with nothing held afterwards, and loads in a
// 200 MiB one; the stored scene holds its 64 MiB until the store lets it go, and a second load
// (144 MiB to decode, which does not fit beside it) makes the store let go of it.
TEST(SceneStore, DecodingIsReservedFirstAndStoredScenesHoldTheirBytes) {
  MemoryBudget small(100u << 20);
  SceneStore refused(1u << 30, {}, &small, 2);
  auto r = refused.put(scene_spec(4096, 3));
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::too_large);  // 144 MiB can never fit in 100 MiB
  EXPECT_NE(r.error().message.find("decoding"), std::string::npos);
  EXPECT_EQ(small.used(), 0u);

  MemoryBudget budget(200u << 20);
  SceneStore store(1u << 30, {}, &budget, 2);
  auto a = store.put(scene_spec(4096, 4));
  ASSERT_TRUE(a.has_value()) << a.error().message;
  EXPECT_GE(budget.used(), 64u << 20);  // the decoded texture, held while stored
  EXPECT_GE(budget.peak(), (2u * 64u + 16u) << 20);
  const std::size_t held = budget.used();
  a = make_error(ErrorCode::internal, "dropped");  // only the store holds it now
  auto b = store.put(scene_spec(4096, 5));         // 144 MiB to decode beside 64 MiB held: evicts
  ASSERT_TRUE(b.has_value()) << b.error().message;
  EXPECT_EQ(store.count(), 1u);
  EXPECT_EQ(budget.used(), held);
  EXPECT_TRUE(store.erase(b->id));
  b = make_error(ErrorCode::internal, "dropped");
  EXPECT_EQ(budget.used(), 0u);
}

// A list holds the scenes its owner put, most recently used first, up to its limit, and
// leaves the order of use as it was; a scene two owners put is in both lists until one erases it.
TEST(SceneStore, ListHoldsAnOwnersScenesMostRecentlyUsedFirst) {
  SceneStore store(1u << 30, {}, nullptr, 2);
  const auto a = store.put(scene_spec(0, 1), {}, "alice");
  const auto b = store.put(scene_spec(0, 2), {}, "alice");
  const auto c = store.put(scene_spec(0, 3), {}, "bob");
  ASSERT_TRUE(a && b && c);
  ASSERT_TRUE(store.get(a->id, "alice"));  // a is now the most recently used
  const auto ids = [&](const std::string& owner, std::size_t limit) {
    std::vector<std::string> out;
    for (const StoredScene& s : store.list(owner, limit)) out.push_back(s.id);
    return out;
  };
  EXPECT_EQ(ids("alice", 10), (std::vector<std::string>{a->id, b->id}));
  EXPECT_EQ(ids("alice", 1), (std::vector<std::string>{a->id}));
  EXPECT_EQ(ids("alice", 10), (std::vector<std::string>{a->id, b->id})) << "order unchanged";
  EXPECT_EQ(ids("bob", 10), (std::vector<std::string>{c->id}));
  EXPECT_TRUE(ids("", 10).empty());
  ASSERT_TRUE(store.put(scene_spec(0, 2), {}, "bob"));
  EXPECT_EQ(ids("bob", 10), (std::vector<std::string>{b->id, c->id}));
  EXPECT_TRUE(store.erase(b->id, "alice"));
  EXPECT_EQ(ids("alice", 10), (std::vector<std::string>{a->id}));
  EXPECT_EQ(ids("bob", 10), (std::vector<std::string>{b->id, c->id}));
  EXPECT_EQ(store.list("bob", 10).front().scene->stats.triangles, 1u);
}

}  // namespace
}  // namespace terrell::service
