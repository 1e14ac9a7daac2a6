// Terrell batch sharding (Kubernetes Indexed Jobs): K `terrell batch --shard i/K` processes,
// run at once, produce exactly the frames of one unsharded run, byte for byte.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/e2e/terrell_binary.h"
#include "tests/support/test_support.h"

namespace terrell::testing {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::vector<std::uint8_t>> frames_in(const std::string& dir) {
  std::map<std::string, std::vector<std::uint8_t>> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("frame_", 0) == 0) out[name] = *read_file(e.path().string());
  }
  return out;
}

int run(const std::string& args) {
  const std::string cmd = std::string(terrell_binary()) + " batch " + args + " > /dev/null 2>&1";
  return std::system(cmd.c_str());
}

TEST(Shards, KShardsMakeExactlyTheFramesOfOneRun) {
  const std::string root = output_dir() + "/shards";
  fs::remove_all(root);
  fs::create_directories(root);
  const std::string batch = root + "/batch.json";
  std::ofstream(batch) << R"({"image": {"width": 48, "height": 48},
    "path": {"frames": 13, "keyframes": [
      {"position": [0, 1.6, 2.5], "orientation": [0, 0, 0, 1], "velocity": [0, 0, 0]},
      {"position": [0, 1.6, -6], "look_at": [2, 1.6, -16], "velocity": [0.3, 0, -0.9]}]}})";
  if (run(batch + " --out " + root + "/one") != 0) {
    const char* req = std::getenv("TERRELL_REQUIRE_GL");
    if (req != nullptr && std::string(req) == "1") FAIL() << "terrell batch failed";
    GTEST_SKIP() << "terrell batch failed (no GL context?)";
  }
  constexpr int kShards = 3;
  std::vector<std::thread> pods;
  std::vector<int> status(kShards, -1);
  for (int i = 0; i < kShards; ++i) {
    pods.emplace_back([&, i] {
      status[static_cast<std::size_t>(i)] = run(batch + " --out " + root + "/sharded --shard " +
                                                std::to_string(i) + "/" + std::to_string(kShards));
    });
  }
  for (auto& p : pods) p.join();
  for (int s : status) EXPECT_EQ(s, 0);
  const auto one = frames_in(root + "/one");
  const auto sharded = frames_in(root + "/sharded");
  EXPECT_EQ(one.size(), 13u);
  ASSERT_EQ(one.size(), sharded.size());
  for (const auto& [name, bytes] : one) {
    ASSERT_TRUE(sharded.count(name)) << name;
    EXPECT_EQ(bytes, sharded.at(name)) << name << " differs";
  }
  // A shard restarted on the same folder (a rescheduled pod) renders nothing twice: its frames
  // keep their modification times.
  std::map<std::string, fs::file_time_type> before;
  for (const auto& [name, bytes] : sharded)
    before[name] = fs::last_write_time(root + "/sharded/" + name);
  EXPECT_EQ(run(batch + " --out " + root + "/sharded --shard 1/3"), 0);
  EXPECT_EQ(frames_in(root + "/sharded"), sharded);
  for (const auto& [name, t] : before)
    EXPECT_EQ(fs::last_write_time(root + "/sharded/" + name), t) << name;
}

}  // namespace
}  // namespace terrell::testing
