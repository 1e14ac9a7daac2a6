// Terrell end-to-end attacks on the data folder's bounds: batch expiry, deletion, quota and
// start-up time with many batches on disk (loopback only, bounded in count and time).
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/e2e/e2e_support.h"
#include "tests/e2e/server_probe.h"
#include "tests/e2e/terrell_binary.h"
#include "tests/support/http_client.h"
#include "tests/support/test_support.h"

namespace terrell::testing {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

const std::map<std::string, std::string> kJson = {{"Content-Type", "application/json"}};

// A tiny one-frame batch: 32x32, the built-in room.
std::string tiny_batch() {
  return json{{"image", {{"width", 32}, {"height", 32}}},
              {"frames", {{{"observer", {{"velocity", {0, 0, -0.5}}}}}}}}
      .dump();
}

struct DiskUse {
  std::uint64_t bytes = 0;   // file sizes
  std::uint64_t blocks = 0;  // what the file system allocated (du)
  std::size_t batches = 0;   // folders under batches/
};

DiskUse disk_use(const std::string& data) {
  DiskUse u;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(data, ec), end; !ec && it != end; it.increment(ec)) {
    struct stat st {};
    if (::lstat(it->path().c_str(), &st) != 0) continue;
    if (S_ISREG(st.st_mode)) u.bytes += static_cast<std::uint64_t>(st.st_size);
    u.blocks += static_cast<std::uint64_t>(st.st_blocks) * 512;
    if (it.depth() == 1 && it->path().parent_path().filename() == "batches") ++u.batches;
  }
  return u;
}

// Polls GET /v1/batches/{id} until `done(state)` or the deadline; returns the last body.
json wait_batch(int port, const std::string& id, const std::function<bool(const json&)>& done,
                std::chrono::seconds timeout) {
  const auto end = Clock::now() + timeout;
  json j;
  do {
    const auto r = http_request(port, "GET", "/v1/batches/" + id);
    j = json::parse(r.body, nullptr, false);
    if (j.is_object()) j["http_status"] = r.status;
    if (done(j)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  } while (Clock::now() < end);
  return j;
}

bool is_done(const json& j) { return j.is_object() && j.value("state", "") == "done"; }

TEST(AttackDisk, FiveHundredCreateDeleteCyclesLeaveTheDiskFlat) {
  const std::string data = fresh_dir("disk", "cycles");
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1"}));
  TERRELL_NEED_SERVER(s);
  const int port = s.port();
  auto cycle = [&](int i) -> bool {
    const auto created = http_request(port, "POST", "/v1/batches", tiny_batch(), kJson);
    EXPECT_EQ(created.status, 202) << "cycle " << i << ": " << created.body;
    if (created.status != 202) return false;
    const std::string id = json::parse(created.body)["id"];
    const auto deleted = http_request(port, "DELETE", "/v1/batches/" + id);
    EXPECT_EQ(deleted.status, 204) << "cycle " << i << ": " << deleted.body;
    EXPECT_EQ(http_request(port, "GET", "/v1/batches/" + id).status, 404) << "cycle " << i;
    return deleted.status == 204;
  };
  // A few cycles first, so the folders that stay (batches/) exist before the measurement.
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(cycle(i));
  auto settle = [&] {
    const auto end = Clock::now() + std::chrono::seconds(30);
    while (disk_use(data).batches > 0 && Clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return disk_use(data);
  };
  const DiskUse before = settle();
  constexpr int kCycles = 500;
  const auto t0 = Clock::now();
  const auto deadline = t0 + std::chrono::seconds(300);
  int cycles = 0;
  while (cycles < kCycles && Clock::now() < deadline) {
    if (!cycle(cycles)) break;
    ++cycles;
  }
  const double took = seconds_since(t0);
  const DiskUse after = settle();
  std::printf(
      "[ disk ] %d create+delete cycles in %.1f s: data folder %llu -> %llu bytes "
      "(%llu -> %llu allocated), %zu batch folders left\n",
      cycles, took, static_cast<unsigned long long>(before.bytes),
      static_cast<unsigned long long>(after.bytes), static_cast<unsigned long long>(before.blocks),
      static_cast<unsigned long long>(after.blocks), after.batches);
  EXPECT_EQ(cycles, kCycles);
  EXPECT_EQ(after.batches, 0u);
  EXPECT_LT(after.blocks, before.blocks + (1u << 20));
  EXPECT_LT(after.bytes, before.bytes + (1u << 20));
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// Copies a finished batch's folder under a new id (its spec.json names the id).
void clone_batch(const fs::path& from, const std::string& from_id, const fs::path& to,
                 const std::string& to_id) {
  fs::copy(from, to, fs::copy_options::recursive);
  const auto bytes = read_file((to / "spec.json").string());
  std::string spec(bytes->begin(), bytes->end());
  spec.replace(spec.find(from_id), from_id.size(), to_id);
  std::ofstream(to / "spec.json", std::ios::trunc) << spec;
}

TEST(AttackDisk, StartUpWithAThousandFinishedBatchesIsFast) {
  const std::string data = fresh_dir("disk", "startup");
  std::string id;
  double empty_start_s = 0.0;
  {
    const auto t0 = Clock::now();
    ServerProcess first(terrell_binary(), server_args(data, {"--workers", "1"}));
    empty_start_s = seconds_since(t0);
    TERRELL_NEED_SERVER(first);
    const auto created = http_request(first.port(), "POST", "/v1/batches", tiny_batch(), kJson);
    ASSERT_EQ(created.status, 202) << created.body;
    id = json::parse(created.body)["id"];
    const json st = wait_batch(first.port(), id, is_done, std::chrono::seconds(60));
    ASSERT_TRUE(is_done(st)) << st.dump();
    ASSERT_EQ(first.terminate(), 0) << first.log();
  }
  constexpr int kBatches = 1000;
  const fs::path batches = fs::path(data) / "batches";
  for (int i = 0; i < kBatches; ++i) {
    char clone[40];
    std::snprintf(clone, sizeof clone, "b-%032x", i);
    clone_batch(batches / id, id, batches / clone, clone);
  }
  ASSERT_EQ(disk_use(data).batches, static_cast<std::size_t>(kBatches + 1));

  // The best of up to three starts: a start-up that read every batch would be slow each time,
  // while one slowed by a neighbour on this shared machine (ctest runs two tests at once) is not.
  double start_s = 1e9;
  std::unique_ptr<ServerProcess> server;
  for (int attempt = 0; attempt < 3 && !(start_s < empty_start_s + 3.0); ++attempt) {
    server.reset();
    const auto t0 = Clock::now();
    server = std::make_unique<ServerProcess>(terrell_binary(),
                                             server_args(data, {"--workers", "1"}), 30000);
    start_s = std::min(start_s, seconds_since(t0));
    ASSERT_TRUE(server->ok()) << server->log();
  }
  ServerProcess& second = *server;
  std::printf(
      "[ disk ] start-up with %d batches: %.2f s (empty data folder: %.2f s), RSS %ld KiB\n",
      kBatches + 1, start_s, empty_start_s, rss_kib(second.pid()));
  EXPECT_LT(start_s, empty_start_s + 3.0);
  // The clones load on first access.
  char last[40];
  std::snprintf(last, sizeof last, "b-%032x", kBatches - 1);
  const auto st = http_request(second.port(), "GET", std::string("/v1/batches/") + last);
  ASSERT_EQ(st.status, 200) << st.body;
  EXPECT_EQ(json::parse(st.body)["state"], "done");
  EXPECT_EQ(json::parse(st.body)["frames_done"], 1);
  const auto frame =
      http_request(second.port(), "GET", std::string("/v1/batches/") + last + "/frames/0");
  EXPECT_EQ(frame.status, 200);
  EXPECT_EQ(frame.header("content-type"), "image/png");
  EXPECT_EQ(http_request(second.port(), "DELETE", std::string("/v1/batches/") + last).status, 204);
  EXPECT_FALSE(fs::exists(batches / last));
  EXPECT_EQ(http_request(second.port(), "GET", std::string("/v1/batches/") + last).status, 404);
  EXPECT_EQ(second.terminate(), 0) << second.log();
}

TEST(AttackDisk, QuotaAndFreeSpaceReserveRefuseWith507) {
  const std::string data = fresh_dir("disk", "quota");
  {
    ServerProcess s(terrell_binary(),
                    server_args(data, {"--workers", "1", "--max-disk-bytes", "1"}));
    TERRELL_NEED_SERVER(s);
    const json info = json::parse(http_request(s.port(), "GET", "/v1/info").body);
    EXPECT_EQ(info["limits"]["max_disk_bytes"], 1);
    EXPECT_EQ(info["limits"]["batch_ttl_s"], 24 * 3600);
    EXPECT_EQ(info["limits"]["min_free_bytes"], 256 << 20);
    const auto r = http_request(s.port(), "POST", "/v1/batches", tiny_batch(), kJson);
    EXPECT_TRUE(is_problem(r, 507, 507));
    EXPECT_NE(r.body.find("quota"), std::string::npos) << r.body;
    EXPECT_EQ(r.body.find(data), std::string::npos) << "the server's path leaked: " << r.body;
    EXPECT_EQ(disk_use(data).batches, 0u);
    EXPECT_EQ(s.terminate(), 0) << s.log();
  }
  ServerProcess s(terrell_binary(),
                  server_args(data, {"--workers", "1", "--min-free-bytes", "1125899906842624"}));
  TERRELL_NEED_SERVER(s);
  const auto r = http_request(s.port(), "POST", "/v1/batches", tiny_batch(), kJson);
  EXPECT_TRUE(is_problem(r, 507, 507));
  EXPECT_NE(r.body.find("free"), std::string::npos) << r.body;
  EXPECT_EQ(disk_use(data).batches, 0u);
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

// The server on a real full disk: its data folder is a 1 MiB tmpfs, mounted in a user and
// mount namespace of its own (`unshare -rm`, no privileges needed where the kernel allows user
// namespaces), with the free-space reserve off so that the writes themselves meet ENOSPC. The
// batch fails at the frame that did not fit, saying which batch and frame and not where the
// server keeps them; every finished frame stays fetchable, one by one and as the archive
// (streamed, nothing written); single renders go on; deleting the batch makes room again.
TEST(AttackDisk, AFullDiskFailsTheBatchAtItsFrameAndLosesNothingFinished) {
  const std::string dir = fresh_dir("disk", "full");
  const std::string data = dir + "/data";
  fs::create_directories(data);
  if (std::system(
          ("unshare -rm sh -c 'mount -t tmpfs -o size=1m tmpfs " + data + "' > /dev/null 2>&1")
              .c_str()) != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs in a user namespace here (unshare -rm: user "
                    "namespaces disabled?), so a full disk cannot be made without root";
  }
  const std::string wrapper = dir + "/on-tmpfs.sh";
  std::ofstream(wrapper) << "#!/bin/sh\nexec unshare -rm sh -c 'mount -t tmpfs -o size=1m tmpfs "
                         << data << " && exec \"$0\" \"$@\"' " << terrell_binary() << " \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  ServerProcess s(wrapper, server_args(data, {"--workers", "1", "--min-free-bytes", "0"}));
  TERRELL_NEED_SERVER(s);
  // 256² frames of the room, tens of KB each: the tmpfs holds a dozen or so.
  json frames = json::array();
  for (int n = 0; n < 60; ++n) {
    frames.push_back({{"observer", {{"velocity", {0, 0, -0.015 * n}}}}});
  }
  const json body = {{"image", {{"width", 256}, {"height", 256}}}, {"frames", frames}};
  const auto created = http_request(s.port(), "POST", "/v1/batches", body.dump(), kJson);
  ASSERT_EQ(created.status, 202) << created.body;
  const std::string id = json::parse(created.body)["id"];
  const json st = wait_batch(
      s.port(), id, [](const json& j) { return j.value("state", "") == "failed"; }, 120s);
  ASSERT_EQ(st.value("state", ""), "failed") << st.dump();
  const int done = st.value("frames_done", -1);
  const std::string error = st.value("error", "");
  std::printf("[ disk ] full tmpfs: batch failed after %d of 60 frames: %s\n", done, error.c_str());
  ASSERT_GT(done, 0);
  ASSERT_LT(done, 60);
  EXPECT_NE(error.find("frame " + std::to_string(done)), std::string::npos) << error;
  EXPECT_NE(error.find("No space left on device"), std::string::npos) << error;
  EXPECT_EQ(error.find(data), std::string::npos) << "the server's path leaked: " << error;
  EXPECT_EQ(error.find(".tmp"), std::string::npos) << "a file name leaked: " << error;
  for (int n = 0; n < done; ++n) {
    const auto f =
        http_request(s.port(), "GET", "/v1/batches/" + id + "/frames/" + std::to_string(n));
    ASSERT_EQ(f.status, 200) << "finished frame " << n << " is lost";
    EXPECT_EQ(f.body.substr(1, 3), "PNG");
  }
  EXPECT_EQ(
      http_request(s.port(), "GET", "/v1/batches/" + id + "/frames/" + std::to_string(done)).status,
      404);
  const auto tar = http_request(s.port(), "GET", "/v1/batches/" + id + "/archive");
  ASSERT_EQ(tar.status, 200) << tar.body;
  for (int n = 0; n < done; ++n) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.png", n);
    EXPECT_NE(tar.body.find(name), std::string::npos) << name << " is not in the archive";
  }
  EXPECT_NE(tar.body.find("timings.json"), std::string::npos);
  const auto single = http_request(s.port(), "POST", "/v1/render",
                                   R"({"image": {"width": 64, "height": 64}})", kJson);
  EXPECT_EQ(single.status, 200) << single.body;
  // Deleting the failed batch gives its space back: a small batch fits again.
  EXPECT_EQ(http_request(s.port(), "DELETE", "/v1/batches/" + id).status, 204);
  const auto again = http_request(s.port(), "POST", "/v1/batches", tiny_batch(), kJson);
  ASSERT_EQ(again.status, 202) << again.body;
  const json st2 = wait_batch(s.port(), json::parse(again.body)["id"], is_done, 60s);
  EXPECT_EQ(st2.value("state", ""), "done") << st2.dump();
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

TEST(AttackDisk, FinishedBatchExpiresAfterItsTtl) {
  const std::string data = fresh_dir("disk", "ttl");
  ServerProcess s(terrell_binary(), server_args(data, {"--workers", "1", "--batch-ttl-s", "1"}));
  TERRELL_NEED_SERVER(s);
  const auto created = http_request(s.port(), "POST", "/v1/batches", tiny_batch(), kJson);
  ASSERT_EQ(created.status, 202) << created.body;
  const std::string id = json::parse(created.body)["id"];
  const json done = wait_batch(s.port(), id, is_done, std::chrono::seconds(60));
  ASSERT_TRUE(is_done(done)) << done.dump();
  const auto t0 = Clock::now();
  const json gone = wait_batch(
      s.port(), id, [](const json& j) { return j.is_object() && j["http_status"] == 404; },
      std::chrono::seconds(10));
  ASSERT_EQ(gone["http_status"], 404) << gone.dump();
  const auto end = Clock::now() + std::chrono::seconds(10);
  while (fs::exists(fs::path(data) / "batches" / id) && Clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_FALSE(fs::exists(fs::path(data) / "batches" / id));
  std::printf("[ disk ] a done batch answered 404 %.2f s after it was seen done (TTL 1 s)\n",
              seconds_since(t0));
  EXPECT_EQ(s.terminate(), 0) << s.log();
}

}  // namespace
}  // namespace terrell::testing
