// Terrell tests: the batch manager (persistence, resume, cancel, archive, limits, threads)
// against a fake FrameRenderer and SceneSource, and the batch CLI's shard selection. No GL.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "service/batch_cli.h"
#include "service/batch_manager.h"
#include "service/batch_runner.h"
#include "tests/support/test_support.h"

namespace terrell::service {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// The frame index travels in observer.position.x (the fakes see only the request).
int frame_index(const api::RenderRequest& r) {
  return r.observer.position ? static_cast<int>(r.observer.position->x) : -1;
}

std::string payload(int n, double velocity) {
  return "frame " + std::to_string(n) + " " + std::to_string(velocity);
}

pipeline::StageTimings timings_for(int n) {
  pipeline::StageTimings t;
  t.faces_render = 1.0 + n;
  t.faces_transfer = 0.5;
  t.sphere = 0.25;
  t.readback = 0.125;
  t.encode = 2.0;
  t.total = 3.875 + n;
  return t;
}

class FakeRenderer : public FrameRenderer {
 public:
  Result<RenderResult> render(const RenderTask& task) override {
    const int n = frame_index(task.request);
    {
      std::unique_lock lk(mu_);
      if (overload_left > 0) {
        --overload_left;
        ++refused;
        return make_error(ErrorCode::overloaded, "queue full");
      }
      if (block_at && *block_at == n && !released_) {
        blocked_ = true;
        cv_.notify_all();
        cv_.wait(lk, [&] { return released_; });
      }
      ++counts[n];
      requests.push_back(task.request);
      scene_keys.insert(task.scene_key);
      if (fail_at && *fail_at == n) return make_error(ErrorCode::invalid_scene, "bad primitive");
    }
    if (delay.count() > 0) std::this_thread::sleep_for(delay);
    RenderResult r;
    std::string text = payload(n, task.request.observer.velocity.z);
    text.append(pad, '.');
    r.output.bytes.assign(text.begin(), text.end());
    r.output.format = task.request.image.format;
    r.output.timings = timings_for(n);
    r.queue_ms = 0.5;
    return r;
  }

  // Waits until a render is blocked at block_at.
  bool wait_blocked(std::chrono::milliseconds timeout = 10s) {
    std::unique_lock lk(mu_);
    return cv_.wait_for(lk, timeout, [&] { return blocked_; });
  }
  void release() {
    std::lock_guard lk(mu_);
    released_ = true;
    cv_.notify_all();
  }
  std::map<int, int> render_counts() {
    std::lock_guard lk(mu_);
    return counts;
  }
  std::vector<api::RenderRequest> seen_requests() {
    std::lock_guard lk(mu_);
    return requests;
  }

  int overload_left = 0;  // set before use
  int refused = 0;
  std::optional<int> block_at;
  std::optional<int> fail_at;
  std::chrono::milliseconds delay{0};
  std::size_t pad = 0;  // bytes added to each frame's payload
  std::set<std::string> scene_keys;

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool blocked_ = false;
  bool released_ = false;
  std::map<int, int> counts;
  std::vector<api::RenderRequest> requests;
};

class FakeSceneSource : public SceneSource {
 public:
  Result<std::shared_ptr<const scene::Scene>> load(const api::SceneSpec& spec,
                                                   std::string* key) override {
    std::lock_guard lk(mu);
    loads.push_back(spec);
    if (spec.kind == api::SceneSpec::Kind::files && spec.files.count("broken.gltf")) {
      return make_error(ErrorCode::invalid_scene, "broken.gltf: not glTF");
    }
    if (key) *key = spec.kind == api::SceneSpec::Kind::builtin ? "builtin:box-room" : "files";
    return std::shared_ptr<const scene::Scene>(std::make_shared<scene::Scene>());
  }
  Result<api::SceneSpec> files_for(const std::string& id) override {
    std::lock_guard lk(mu);
    if (auto it = stored.find(id); it != stored.end()) return it->second;
    return make_error(ErrorCode::not_found, "no scene '" + id + "'");
  }

  std::mutex mu;
  std::map<std::string, api::SceneSpec> stored;
  std::vector<api::SceneSpec> loads;
};

// A fresh folder per test under the test output folder.
std::string temp_dir(const std::string& name) {
  const fs::path dir = fs::path(terrell::testing::output_dir()) / "batch" / name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir.string();
}

api::RenderRequest frame_request(int n) {
  api::RenderRequest r;
  r.observer.position = glm::dvec3(n, 1.0, 5.0);
  r.observer.velocity = glm::dvec3(0.0, 0.0, -0.01 * n);
  r.image.width = 64;
  r.image.height = 48;
  return r;
}

api::BatchBody make_body(int frames) {
  api::BatchBody body;
  for (int n = 0; n < frames; ++n) body.frames.push_back(frame_request(n));
  body.source_json = R"({"frames": "as received"})";
  return body;
}

bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout = 10s) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(2ms);
  }
  return done();
}

BatchState state_of(const BatchManager& m, const std::string& id) {
  auto s = m.status(id);
  return s ? s->state : BatchState::failed;
}

bool finished(const BatchManager& m, const std::string& id) {
  const auto s = state_of(m, id);
  return s == BatchState::done || s == BatchState::failed || s == BatchState::cancelled;
}

std::string as_text(const std::vector<std::uint8_t>& v) { return std::string(v.begin(), v.end()); }

// ---- a small ustar reader for the archive test --------------------------------------------

struct TarMember {
  std::string name;
  std::string data;
};

std::uint64_t octal_field(const char* p, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n && p[i] >= '0' && p[i] <= '7'; ++i) v = v * 8 + (p[i] - '0');
  return v;
}

// Walks the headers; fails the test on a bad magic, checksum or truncated file.
fs::path batch_dir(const std::string& dir, const std::string& id) {
  return fs::path(dir) / "batches" / id;
}

// The archive's bytes as the server sends them: its parts, files read.
std::string archive_bytes(const std::vector<BodyPart>& parts) {
  std::string out;
  for (const BodyPart& p : parts) {
    if (p.file.empty()) {
      out += p.bytes;
      continue;
    }
    auto bytes = terrell::testing::read_file(p.file.string());
    EXPECT_TRUE(bytes.has_value()) << p.file;
    EXPECT_EQ(bytes ? bytes->size() : 0u, p.file_bytes) << p.file;
    if (bytes) out.append(bytes->begin(), bytes->end());
  }
  return out;
}

std::vector<TarMember> read_tar(const std::vector<BodyPart>& parts) {
  std::vector<TarMember> out;
  const std::string tar = archive_bytes(parts);
  EXPECT_EQ(tar.size() % 512, 0u);
  std::size_t at = 0;
  while (at + 512 <= tar.size()) {
    const char* h = tar.data() + at;
    if (std::all_of(h, h + 512, [](char c) { return c == 0; })) {
      // The end: two zero blocks.
      EXPECT_EQ(at + 1024, tar.size());
      return out;
    }
    EXPECT_EQ(std::string(h + 257, 5), "ustar");
    EXPECT_EQ(h[156], '0');
    unsigned sum = 0;
    for (std::size_t i = 0; i < 512; ++i) {
      sum += (i >= 148 && i < 156) ? static_cast<unsigned>(' ') : static_cast<unsigned char>(h[i]);
    }
    EXPECT_EQ(octal_field(h + 148, 8), sum);
    TarMember m;
    m.name = std::string(h, strnlen(h, 100));
    const std::uint64_t size = octal_field(h + 124, 12);
    at += 512;
    if (at + size > tar.size()) {
      ADD_FAILURE() << "truncated member " << m.name;
      return out;
    }
    m.data = tar.substr(at, size);
    at += (size + 511) / 512 * 512;
    out.push_back(std::move(m));
  }
  ADD_FAILURE() << "no end-of-archive blocks";
  return out;
}

// ---- tests --------------------------------------------------------------------------------

// Frames that reuse the sky run grouped by place, each group where its first frame is; frames
// that do not keep their places in the order; frame numbers are untouched (the order is of
// indices).
TEST(BatchRunOrder, FramesThatReuseTheSkyRunGroupedByPlace) {
  auto at = [](double x, bool reuse) {
    api::RenderRequest r;
    r.observer.position = glm::dvec3(x, 1.0, 5.0);
    r.render.sky_reuse = reuse;
    return r;
  };
  const std::vector<api::RenderRequest> frames = {at(0, true),  at(1, true), at(0, true),
                                                  at(0, false), at(1, true), at(0, true)};
  EXPECT_EQ(run_order("builtin:box-room", frames), (std::vector<std::size_t>{0, 2, 5, 1, 4, 3}));
  std::vector<api::RenderRequest> fresh = frames;
  for (auto& r : fresh) r.render.sky_reuse = false;
  EXPECT_EQ(run_order("builtin:box-room", fresh), (std::vector<std::size_t>{0, 1, 2, 3, 4, 5}))
      << "without sky reuse, frame order";
  EXPECT_NE(sky_place("builtin:box-room", frames[0]), sky_place("sha256:other", frames[0]));
  EXPECT_EQ(sky_place("builtin:box-room", frames[3]), 0u);
}

TEST(BatchManager, RunsToDoneFramesAndTotals) {
  const std::string dir = temp_dir("done");
  FakeRenderer renderer;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());
  api::BatchBody body = make_body(5);
  body.frames[4].image.format = api::ImageFormat::exr;
  auto id = m.create(body);
  ASSERT_TRUE(id) << id.error().message;
  EXPECT_EQ(id->rfind("b-", 0), 0u);
  EXPECT_EQ(id->size(), 34u);
  ASSERT_TRUE(wait_until([&] { return finished(m, *id); }));

  auto s = m.status(*id);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state, BatchState::done);
  EXPECT_EQ(s->frames_done, 5u);
  EXPECT_EQ(s->frames_total, 5u);
  EXPECT_TRUE(s->error.empty());
  pipeline::StageTimings want;
  for (int n = 0; n < 5; ++n) {
    want.faces_render += timings_for(n).faces_render;
    want.total += timings_for(n).total;
    want.encode += timings_for(n).encode;
  }
  EXPECT_DOUBLE_EQ(s->totals.faces_render, want.faces_render);
  EXPECT_DOUBLE_EQ(s->totals.total, want.total);
  EXPECT_DOUBLE_EQ(s->totals.encode, want.encode);
  // The runner lets go of a batch just after it reads as done (the done marker is written
  // first): the queue empties a moment later.
  EXPECT_TRUE(wait_until([&] { return m.batches_pending() == 0; }));

  for (int n = 0; n < 5; ++n) {
    std::string type;
    auto f = m.frame(*id, static_cast<std::size_t>(n), &type);
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(as_text(*f), payload(n, -0.01 * n));
    EXPECT_EQ(type, n == 4 ? "image/x-exr" : "image/png");
  }
  std::string type;
  EXPECT_EQ(m.frame(*id, 5, &type).error().code, ErrorCode::not_found);

  // The layout on disk.
  const fs::path b = fs::path(dir) / "batches" / *id;
  EXPECT_TRUE(fs::is_regular_file(b / "request.json"));
  EXPECT_EQ(as_text(*terrell::testing::read_file((b / "request.json").string())), body.source_json);
  EXPECT_TRUE(fs::is_regular_file(b / "spec.json"));
  EXPECT_TRUE(fs::is_regular_file(b / "frames" / "frame_000000.png"));
  EXPECT_TRUE(fs::is_regular_file(b / "frames" / "frame_000000.json"));
  EXPECT_TRUE(fs::is_regular_file(b / "frames" / "frame_000004.exr"));
  // The done marker: what start() reads instead of the spec, and when the TTL starts.
  EXPECT_EQ(as_text(*terrell::testing::read_file((b / "state").string())).rfind("done\nbytes ", 0),
            0u);
  for (const auto& [n, count] : renderer.render_counts()) EXPECT_EQ(count, 1) << "frame " << n;
  EXPECT_EQ(renderer.scene_keys, std::set<std::string>{"builtin:box-room"});
  ASSERT_EQ(scenes.loads.size(), 1u);  // once per batch
  EXPECT_EQ(scenes.loads[0].kind, api::SceneSpec::Kind::builtin);

  // The status survives a restart (loaded from disk).
  m.stop();
  FakeRenderer renderer2;
  BatchManager m2(dir, renderer2, scenes);
  auto s2 = m2.status(*id);
  ASSERT_TRUE(s2);
  EXPECT_EQ(s2->state, BatchState::done);
  EXPECT_EQ(s2->frames_done, 5u);
  EXPECT_DOUBLE_EQ(s2->totals.total, want.total);
}

TEST(BatchManager, ArchiveHoldsEveryFinishedFrameOnce) {
  const std::string dir = temp_dir("archive");
  FakeRenderer renderer;
  renderer.block_at = 3;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());
  api::BatchBody body = make_body(6);
  body.frames[1].image.format = api::ImageFormat::exr;
  auto id = m.create(body);
  ASSERT_TRUE(id);
  ASSERT_TRUE(renderer.wait_blocked());
  EXPECT_EQ(state_of(m, *id), BatchState::running);

  // Unfinished: frames 0..2 only.
  auto partial = m.archive(*id);
  ASSERT_TRUE(partial) << partial.error().message;
  {
    auto members = read_tar(*partial);
    std::vector<std::string> names;
    for (const auto& mem : members) names.push_back(mem.name);
    EXPECT_EQ(names, (std::vector<std::string>{"frame_000000.png", "frame_000001.exr",
                                               "frame_000002.png", "timings.json"}));
  }

  renderer.release();
  ASSERT_TRUE(wait_until([&] { return finished(m, *id); }));
  auto parts = m.archive(*id);
  ASSERT_TRUE(parts) << parts.error().message;
  // Streamed from the frames: nothing is written into the batch's folder.
  EXPECT_FALSE(fs::exists(batch_dir(dir, *id) / "archive.tar"));
  const auto members = read_tar(*parts);
  ASSERT_EQ(members.size(), 7u);
  for (int n = 0; n < 6; ++n) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.%s", n, n == 1 ? "exr" : "png");
    EXPECT_EQ(members[static_cast<std::size_t>(n)].name, name);
    EXPECT_EQ(members[static_cast<std::size_t>(n)].data, payload(n, -0.01 * n));
  }
  ASSERT_EQ(members[6].name, "timings.json");
  const auto j = nlohmann::json::parse(members[6].data);
  ASSERT_EQ(j.at("frames").size(), 6u);
  double total = 0.0;
  for (std::size_t n = 0; n < 6; ++n) {
    EXPECT_EQ(j["frames"][n]["frame"].get<std::size_t>(), n);
    // Listed frames: the observer's world time (0 here), no proper time (that is a timed
    // path's).
    EXPECT_EQ(j["frames"][n]["time"].get<double>(), 0.0);
    EXPECT_FALSE(j["frames"][n].contains("proper_time"));
    EXPECT_DOUBLE_EQ(j["frames"][n]["timings"]["total"].get<double>(),
                     timings_for(static_cast<int>(n)).total);
    total += timings_for(static_cast<int>(n)).total;
  }
  EXPECT_DOUBLE_EQ(j["totals"]["total"].get<double>(), total);
  // Asked again with nothing new, the same members come back.
  auto again = m.archive(*id);
  ASSERT_TRUE(again);
  const auto members_again = read_tar(*again);
  ASSERT_EQ(members_again.size(), members.size());
  for (std::size_t i = 0; i < members.size(); ++i) {
    EXPECT_EQ(members_again[i].name, members[i].name);
    EXPECT_EQ(members_again[i].data, members[i].data);
  }
}

TEST(BatchManager, RestartFinishesWithoutRenderingAnyFrameTwice) {
  const std::string dir = temp_dir("restart");
  FakeSceneSource scenes;
  api::BatchBody body = make_body(12);
  // Every field of the request, to check what a resumed batch reads back from spec.json.
  body.frames[7].observer.orientation = glm::dvec4(0.1, 0.2, 0.3, 0.9273618495495703);
  body.frames[8].observer.look_at = glm::dvec3(1.0 / 3.0, -2.5e-7, 1e300);
  body.frames[8].observer.up = glm::dvec3(0.0, 0.0, 1.0);
  body.frames[9].image.fov_y = 47.123456789012345;
  body.frames[9].image.format = api::ImageFormat::exr;
  body.frames[10].render.method = pipeline::Method::plain;
  body.frames[10].render.face_size = 256;
  body.frames[10].render.tessellation = 48;
  body.frames[11].observer.velocity = glm::dvec3(0.1, -0.7, 0.6999999999999999);
  // The methods', effects', projections' and backgrounds' fields.
  body.frames[9].image.projection = physics::Projection::equirect;
  body.frames[9].image.exposure = -1.25;
  body.frames[9].image.tonemap = pipeline::Tonemap::aces;
  body.frames[9].image.doppler_channel = true;
  body.frames[9].image.exr_compression = "piz";
  body.frames[10].image.png_level = 7;
  body.frames[9].render.method = pipeline::Method::exact;
  body.frames[9].render.effects.doppler = true;
  body.frames[9].render.effects.searchlight = true;
  body.frames[9].render.illuminant_k = 5123.5;
  body.frames[11].render.method = pipeline::Method::polygon;
  body.frames[11].render.polygon_subdivision = 3;
  body.frames[9].background.kind = pipeline::Background::Kind::stars;
  body.frames[9].background.star_count = 777;
  body.frames[9].background.star_seed = 42;
  body.frames[9].background.star_brightness = 0.3;
  body.frames[8].background.kind = pipeline::Background::Kind::color;
  body.frames[8].background.color = glm::dvec3(0.25, 0.5, 1.0 / 3.0);
  // A timed path's world and proper times, and moving bodies.
  for (std::size_t n = 0; n < body.frames.size(); ++n) {
    body.frames[n].observer.time = 1.5 * static_cast<double>(n) + 0.1;
    body.frames[n].observer.proper_time = 1.2 * static_cast<double>(n);
  }
  body.frames[9].motions = {{"box-red", -1, {0.9, 0.0, 0.0}}, {"", 3, {0.0, 0.0, -0.5}}};
  const auto sky = std::make_shared<const std::vector<std::uint8_t>>(
      std::vector<std::uint8_t>{0x89, 'P', 'N', 'G', 0, 1, 2, 255});
  for (int n : {10, 11}) {
    body.frames[static_cast<std::size_t>(n)].background.kind =
        pipeline::Background::Kind::environment;
    body.frames[static_cast<std::size_t>(n)].background.environment = sky;
  }

  FakeRenderer first;
  first.block_at = 4;
  std::string id;
  {
    auto m = std::make_unique<BatchManager>(dir, first, scenes);
    ASSERT_TRUE(m->start());
    auto created = m->create(body);
    ASSERT_TRUE(created);
    id = *created;
    ASSERT_TRUE(first.wait_blocked());
    // stop() waits for the frame in progress: release it while the manager is being stopped.
    std::thread stopper([&] { m.reset(); });
    std::this_thread::sleep_for(100ms);
    first.release();
    stopper.join();
  }
  const auto before = first.render_counts();
  ASSERT_GE(before.size(), 5u);  // frames 0..4 (4 was in progress)
  ASSERT_LT(before.size(), 12u);

  FakeRenderer second;
  BatchManager m2(dir, second, scenes);
  auto s = m2.status(id);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state, BatchState::queued);
  EXPECT_EQ(s->frames_done, before.size());
  ASSERT_TRUE(m2.start());
  ASSERT_TRUE(wait_until([&] { return finished(m2, id); }));
  s = m2.status(id);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state, BatchState::done);
  EXPECT_EQ(s->frames_done, 12u);

  std::map<int, int> all = before;
  for (const auto& [n, c] : second.render_counts()) all[n] += c;
  ASSERT_EQ(all.size(), 12u);
  for (const auto& [n, c] : all) EXPECT_EQ(c, 1) << "frame " << n << " rendered " << c << " times";
  for (int n = 0; n < 12; ++n) {
    std::string type;
    auto f = m2.frame(id, static_cast<std::size_t>(n), &type);
    ASSERT_TRUE(f);
    EXPECT_EQ(as_text(*f),
              payload(n, body.frames[static_cast<std::size_t>(n)].observer.velocity.z));
  }

  // The resumed frames' requests are exactly the originals.
  for (const auto& r : second.seen_requests()) {
    const auto& want = body.frames[static_cast<std::size_t>(frame_index(r))];
    EXPECT_EQ(r.observer.position, want.observer.position);
    EXPECT_EQ(r.observer.orientation, want.observer.orientation);
    EXPECT_EQ(r.observer.look_at, want.observer.look_at);
    EXPECT_EQ(r.observer.up, want.observer.up);
    EXPECT_EQ(r.observer.velocity, want.observer.velocity);
    EXPECT_EQ(r.observer.time, want.observer.time);
    EXPECT_EQ(r.observer.proper_time, want.observer.proper_time);
    ASSERT_EQ(r.motions.size(), want.motions.size());
    for (std::size_t k = 0; k < r.motions.size(); ++k) {
      EXPECT_EQ(r.motions[k].node, want.motions[k].node);
      EXPECT_EQ(r.motions[k].node_index, want.motions[k].node_index);
      EXPECT_EQ(r.motions[k].velocity, want.motions[k].velocity);
    }
    EXPECT_EQ(r.image.width, want.image.width);
    EXPECT_EQ(r.image.height, want.image.height);
    EXPECT_EQ(r.image.fov_y, want.image.fov_y);
    EXPECT_EQ(r.image.format, want.image.format);
    EXPECT_EQ(r.render.method, want.render.method);
    EXPECT_EQ(r.render.face_size, want.render.face_size);
    EXPECT_EQ(r.render.tessellation, want.render.tessellation);
    EXPECT_EQ(r.image.projection, want.image.projection);
    EXPECT_EQ(r.image.exposure, want.image.exposure);
    EXPECT_EQ(r.image.tonemap, want.image.tonemap);
    EXPECT_EQ(r.image.doppler_channel, want.image.doppler_channel);
    EXPECT_EQ(r.image.png_level, want.image.png_level);
    EXPECT_EQ(r.image.exr_compression, want.image.exr_compression);
    EXPECT_EQ(r.render.effects.doppler, want.render.effects.doppler);
    EXPECT_EQ(r.render.effects.searchlight, want.render.effects.searchlight);
    EXPECT_EQ(r.render.illuminant_k, want.render.illuminant_k);
    EXPECT_EQ(r.render.polygon_subdivision, want.render.polygon_subdivision);
    EXPECT_EQ(r.background.kind, want.background.kind);
    EXPECT_EQ(r.background.color, want.background.color);
    EXPECT_EQ(r.background.star_count, want.background.star_count);
    EXPECT_EQ(r.background.star_seed, want.background.star_seed);
    EXPECT_EQ(r.background.star_brightness, want.background.star_brightness);
    EXPECT_EQ(r.background.environment == nullptr, want.background.environment == nullptr);
    if (r.background.environment) {
      EXPECT_EQ(*r.background.environment, *sky);
    }
  }
  EXPECT_GE(second.seen_requests().size(), 5u);  // frames 7..11 at least were resumed
}

TEST(BatchManager, CrashLeftoversAreCleanedAndMissingFramesRerendered) {
  const std::string dir = temp_dir("leftovers");
  FakeSceneSource scenes;
  std::string id;
  {
    FakeRenderer r;
    BatchManager m(dir, r, scenes);
    ASSERT_TRUE(m.start());
    auto created = m.create(make_body(5));
    ASSERT_TRUE(created);
    id = *created;
    ASSERT_TRUE(wait_until([&] { return finished(m, id); }));
  }
  const fs::path frames = fs::path(dir) / "batches" / id / "frames";
  // A crash while writing frame 3: its timings landed, the image only as a temporary.
  fs::rename(frames / "frame_000003.png", frames / "frame_000003.png.tmp");
  // And a create() that never finished.
  fs::create_directories(fs::path(dir) / "batches" / "b-0123.tmp" / "frames");

  FakeRenderer r2;
  BatchManager m2(dir, r2, scenes);
  ASSERT_TRUE(m2.start());
  ASSERT_TRUE(wait_until([&] { return finished(m2, id); }));
  EXPECT_EQ(state_of(m2, id), BatchState::done);
  EXPECT_EQ(r2.render_counts(), (std::map<int, int>{{3, 1}}));
  EXPECT_FALSE(fs::exists(frames / "frame_000003.png.tmp"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "batches" / "b-0123.tmp"));
}

TEST(BatchManager, CancelStopsTheBatchAndIsPersisted) {
  const std::string dir = temp_dir("cancel");
  FakeRenderer renderer;
  renderer.block_at = 2;
  FakeSceneSource scenes;
  std::string id;
  {
    BatchManager m(dir, renderer, scenes);
    ASSERT_TRUE(m.start());
    auto created = m.create(make_body(10));
    ASSERT_TRUE(created);
    id = *created;
    ASSERT_TRUE(renderer.wait_blocked());
    ASSERT_TRUE(m.cancel(id));
    renderer.release();
    ASSERT_TRUE(wait_until([&] { return m.batches_pending() == 0; }));
    auto s = m.status(id);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->state, BatchState::cancelled);
    EXPECT_LE(s->frames_done, 3u);
    EXPECT_TRUE(m.cancel(id));  // again: nothing to do
  }
  EXPECT_LE(renderer.render_counts().size(), 3u);
  // After a restart it stays cancelled and is not resumed.
  FakeRenderer r2;
  BatchManager m2(dir, r2, scenes);
  ASSERT_TRUE(m2.start());
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(state_of(m2, id), BatchState::cancelled);
  EXPECT_TRUE(r2.render_counts().empty());
  EXPECT_EQ(m2.batches_pending(), 0u);
}

TEST(BatchManager, CancelWhileQueued) {
  const std::string dir = temp_dir("cancel_queued");
  FakeRenderer renderer;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);  // not started: nothing runs
  auto id = m.create(make_body(3));
  ASSERT_TRUE(id);
  EXPECT_EQ(state_of(m, *id), BatchState::queued);
  EXPECT_EQ(m.batches_pending(), 1u);
  ASSERT_TRUE(m.cancel(*id));
  EXPECT_EQ(m.batches_pending(), 0u);
  ASSERT_TRUE(m.start());
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(state_of(m, *id), BatchState::cancelled);
  EXPECT_TRUE(renderer.render_counts().empty());
}

TEST(BatchManager, UnknownAndHostileIdsAreNotFound) {
  const std::string dir = temp_dir("ids");
  FakeRenderer renderer;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());
  // Something a path-traversing id could reach.
  fs::create_directories(fs::path(dir) / "evil" / "frames");
  std::ofstream(fs::path(dir) / "evil" / "spec.json") << "{}";
  const std::vector<std::string> ids = {"b-0123456789abcdef0123456789abcdef",
                                        "",
                                        "b-",
                                        "../evil",
                                        "b-../../evil",
                                        "b-a/b",
                                        "b-a\\b",
                                        "B-ABC",
                                        "b-abc.tmp",
                                        "b-abc\n",
                                        std::string("b-a\0b", 5),
                                        "/etc/passwd",
                                        std::string(200, 'b')};
  for (const std::string& id : ids) {
    SCOPED_TRACE(id);
    EXPECT_EQ(m.status(id).error().code, ErrorCode::not_found);
    std::string type;
    EXPECT_EQ(m.frame(id, 0, &type).error().code, ErrorCode::not_found);
    EXPECT_EQ(m.archive(id).error().code, ErrorCode::not_found);
    EXPECT_EQ(m.cancel(id).error().code, ErrorCode::not_found);
    EXPECT_EQ(m.remove(id).error().code, ErrorCode::not_found);
  }
  EXPECT_TRUE(fs::exists(fs::path(dir) / "evil" / "spec.json"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "evil" / "archive.tar"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "evil" / "state"));
}

TEST(BatchManager, UnusableDataDirIsAnIoError) {
  const std::string dir = temp_dir("unusable");
  const std::string file = dir + "/not-a-folder";
  std::ofstream(file) << "x";
  FakeRenderer renderer;
  FakeSceneSource scenes;
  const std::vector<std::string> dirs = {file, file + "/sub", "/proc/terrell-batch-test"};
  for (const std::string& data : dirs) {
    SCOPED_TRACE(data);
    BatchManager m(data, renderer, scenes);
    auto st = m.start();
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, ErrorCode::io);
    EXPECT_NE(st.error().message.find(data), std::string::npos) << st.error().message;
    auto id = m.create(make_body(2));
    ASSERT_FALSE(id);
    EXPECT_EQ(id.error().code, ErrorCode::io);
    EXPECT_FALSE(id.error().message.empty());
    EXPECT_EQ(m.batches_pending(), 0u);
  }
  EXPECT_EQ(as_text(*terrell::testing::read_file(file)), "x");
}

TEST(BatchManager, QueueLimitIsOverloaded) {
  const std::string dir = temp_dir("overload");
  FakeRenderer renderer;
  FakeSceneSource scenes;
  BatchLimits limits;
  limits.max_batches_queued = 2;
  BatchManager m(dir, renderer, scenes, limits);
  for (int i = 0; i < 2; ++i) {
    auto id = m.create(make_body(1));
    ASSERT_TRUE(id) << id.error().message;
  }
  EXPECT_EQ(m.batches_pending(), 2u);
  auto third = m.create(make_body(1));
  ASSERT_FALSE(third);
  EXPECT_EQ(third.error().code, ErrorCode::overloaded);
  // Nothing of the refused batch is on disk.
  std::size_t folders = 0;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "batches")) {
    (void)e;
    ++folders;
  }
  EXPECT_EQ(folders, 2u);
  ASSERT_TRUE(m.start());
  ASSERT_TRUE(wait_until([&] { return m.batches_pending() == 0; }));
  auto fourth = m.create(make_body(1));
  EXPECT_TRUE(fourth) << fourth.error().message;
}

TEST(BatchManager, OverloadedRendererIsRetriedNotFailed) {
  const std::string dir = temp_dir("retry");
  FakeRenderer renderer;
  renderer.overload_left = 3;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());
  auto id = m.create(make_body(4));
  ASSERT_TRUE(id);
  ASSERT_TRUE(wait_until([&] { return finished(m, *id); }));
  EXPECT_EQ(state_of(m, *id), BatchState::done);
  EXPECT_EQ(renderer.refused, 3);
  for (const auto& [n, c] : renderer.render_counts()) EXPECT_EQ(c, 1) << n;
  EXPECT_EQ(renderer.render_counts().size(), 4u);
}

TEST(BatchManager, FrameErrorFailsTheBatchAndTheQueueMovesOn) {
  const std::string dir = temp_dir("fail");
  FakeRenderer renderer;
  renderer.fail_at = 2;
  FakeSceneSource scenes;
  std::string bad_id, good_id;
  {
    BatchManager m(dir, renderer, scenes);
    ASSERT_TRUE(m.start());
    auto bad = m.create(make_body(5));
    ASSERT_TRUE(bad);
    bad_id = *bad;
    api::BatchBody body = make_body(2);  // frames 0, 1: fine
    auto good = m.create(body);
    ASSERT_TRUE(good);
    good_id = *good;
    ASSERT_TRUE(wait_until([&] { return finished(m, bad_id) && finished(m, good_id); }));
    auto s = m.status(bad_id);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->state, BatchState::failed);
    EXPECT_NE(s->error.find("frame 2"), std::string::npos) << s->error;
    EXPECT_NE(s->error.find("bad primitive"), std::string::npos) << s->error;
    EXPECT_EQ(s->frames_done, 2u);
    EXPECT_EQ(state_of(m, good_id), BatchState::done);
  }
  FakeRenderer r2;
  BatchManager m2(dir, r2, scenes);
  ASSERT_TRUE(m2.start());
  auto s = m2.status(bad_id);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state, BatchState::failed);
  EXPECT_NE(s->error.find("bad primitive"), std::string::npos) << s->error;
  std::this_thread::sleep_for(30ms);
  EXPECT_TRUE(r2.render_counts().empty());
}

TEST(BatchManager, SceneFilesAreStoredWithTheBatch) {
  const std::string dir = temp_dir("scene_files");
  FakeRenderer renderer;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());

  api::BatchBody body = make_body(2);
  body.scene.kind = api::SceneSpec::Kind::files;
  body.scene.main_file = "scene.gltf";
  body.scene.files["scene.gltf"] = {'{', '}'};
  body.scene.files["textures/wood grain.png"] = {1, 2, 3};
  body.scene.files["buffers/a/b.bin"] = {0, 255};
  auto id = m.create(body);
  ASSERT_TRUE(id) << id.error().message;
  ASSERT_TRUE(wait_until([&] { return finished(m, *id); }));
  EXPECT_EQ(state_of(m, *id), BatchState::done);
  const fs::path scene_dir = fs::path(dir) / "batches" / *id / "scene";
  EXPECT_EQ(terrell::testing::read_file((scene_dir / "textures/wood grain.png").string()),
            (std::vector<std::uint8_t>{1, 2, 3}));
  {
    std::lock_guard lk(scenes.mu);
    ASSERT_EQ(scenes.loads.size(), 1u);
    EXPECT_EQ(scenes.loads[0].kind, api::SceneSpec::Kind::files);
    EXPECT_EQ(scenes.loads[0].main_file, "scene.gltf");
    EXPECT_EQ(scenes.loads[0].files, body.scene.files);
  }

  // A stored scene id: its files are copied into the batch.
  api::SceneSpec stored;
  stored.kind = api::SceneSpec::Kind::files;
  stored.main_file = "model.glb";
  stored.files["model.glb"] = {'g', 'l', 'T', 'F'};
  scenes.stored["sha256:abc"] = stored;
  api::BatchBody by_id = make_body(1);
  by_id.scene.kind = api::SceneSpec::Kind::id;
  by_id.scene.id = "sha256:abc";
  auto id2 = m.create(by_id);
  ASSERT_TRUE(id2) << id2.error().message;
  ASSERT_TRUE(wait_until([&] { return finished(m, *id2); }));
  EXPECT_EQ(state_of(m, *id2), BatchState::done);
  EXPECT_TRUE(fs::is_regular_file(fs::path(dir) / "batches" / *id2 / "scene" / "model.glb"));
  {
    std::lock_guard lk(scenes.mu);
    ASSERT_EQ(scenes.loads.size(), 2u);
    EXPECT_EQ(scenes.loads[1].files, stored.files);
  }
  by_id.scene.id = "sha256:unknown";
  EXPECT_EQ(m.create(by_id).error().code, ErrorCode::not_found);

  // A scene the loader rejects fails the batch.
  api::BatchBody broken = make_body(1);
  broken.scene.kind = api::SceneSpec::Kind::files;
  broken.scene.files["broken.gltf"] = {'x'};
  auto id3 = m.create(broken);
  ASSERT_TRUE(id3);
  ASSERT_TRUE(wait_until([&] { return finished(m, *id3); }));
  auto s3 = m.status(*id3);
  ASSERT_TRUE(s3);
  EXPECT_EQ(s3->state, BatchState::failed);
  EXPECT_NE(s3->error.find("not glTF"), std::string::npos) << s3->error;
}

TEST(BatchManager, UnsafeSceneFileNamesAreRefusedAndNothingIsLeft) {
  const std::string dir = temp_dir("unsafe");
  FakeRenderer renderer;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());
  for (const std::string key : {"../escape.bin", "/abs.bin", "a/../../b.bin", "a//b.bin", "./a",
                                "a\\..\\b", "dir/", ".."}) {
    SCOPED_TRACE(key);
    api::BatchBody body = make_body(1);
    body.scene.kind = api::SceneSpec::Kind::files;
    body.scene.main_file = "scene.gltf";
    body.scene.files["scene.gltf"] = {'{', '}'};
    body.scene.files[key] = {1};
    auto id = m.create(body);
    ASSERT_FALSE(id);
    EXPECT_EQ(id.error().code, ErrorCode::invalid_argument);
  }
  api::BatchBody empty;
  EXPECT_EQ(m.create(empty).error().code, ErrorCode::invalid_argument);
  api::BatchBody nan = make_body(1);
  nan.frames[0].observer.velocity.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(m.create(nan).error().code, ErrorCode::invalid_argument);
  EXPECT_TRUE(fs::is_empty(fs::path(dir) / "batches"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "escape.bin"));
  EXPECT_EQ(m.batches_pending(), 0u);
}

TEST(BatchManager, ManyThreadsReadWhileItRuns) {
  const std::string dir = temp_dir("threads");
  FakeRenderer renderer;
  renderer.delay = 2ms;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());
  auto id = m.create(make_body(40));
  ASSERT_TRUE(id);
  std::atomic<int> errors{0};
  std::atomic<bool> done{false};
  std::vector<std::thread> readers;
  for (int t = 0; t < 8; ++t) {
    readers.emplace_back([&, t] {
      std::size_t last = 0;
      while (!done.load()) {
        auto s = m.status(*id);
        if (!s || s->frames_done < last || s->frames_total != 40) ++errors;
        if (s) last = s->frames_done;
        for (std::size_t n = 0; n < last; ++n) {
          std::string type;
          auto f = m.frame(*id, n, &type);
          if (!f || as_text(*f) != payload(static_cast<int>(n), -0.01 * static_cast<double>(n))) {
            ++errors;
          }
        }
        if (t == 0 && !m.archive(*id)) ++errors;
        if (s && s->state == BatchState::done) done = true;
      }
    });
  }
  for (auto& r : readers) r.join();
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(state_of(m, *id), BatchState::done);
  EXPECT_EQ(renderer.render_counts().size(), 40u);
}

TEST(BatchManager, ResumesInCreationOrder) {
  const std::string dir = temp_dir("order");
  FakeSceneSource scenes;
  std::vector<std::string> ids;
  {
    FakeRenderer r;
    BatchManager m(dir, r, scenes);  // never started: everything stays queued
    for (int i = 0; i < 5; ++i) {
      api::BatchBody body = make_body(2);
      for (auto& f : body.frames) f.observer.velocity.x = 0.1 * i;  // tells the batches apart
      auto id = m.create(body);
      ASSERT_TRUE(id);
      ids.push_back(*id);
    }
  }
  // The second manager finishes them in creation order, one batch after the other.
  FakeRenderer r2;
  BatchManager m2(dir, r2, scenes);
  ASSERT_TRUE(m2.start());
  ASSERT_TRUE(wait_until([&] { return m2.batches_pending() == 0; }));
  for (const auto& id : ids) EXPECT_EQ(state_of(m2, id), BatchState::done);
  std::vector<double> order;
  for (const auto& r : r2.seen_requests()) order.push_back(r.observer.velocity.x);
  ASSERT_EQ(order.size(), 10u);
  for (std::size_t k = 0; k < order.size(); ++k) {
    EXPECT_DOUBLE_EQ(order[k], 0.1 * static_cast<double>(k / 2)) << k;
  }
}

// ---- bounded disk: expiry, delete, quota, lazy start-up -----------------------------------

api::BatchBody body_of(const std::vector<int>& frames) {
  api::BatchBody body;
  for (int n : frames) body.frames.push_back(frame_request(n));
  body.source_json = R"({"frames": "as received"})";
  return body;
}

std::vector<int> range_of(int from, int count) {
  std::vector<int> v;
  for (int n = from; n < from + count; ++n) v.push_back(n);
  return v;
}

// The sizes of the regular files under `dir` (what the quota counts).
std::uint64_t bytes_under(const fs::path& dir) {
  std::uint64_t total = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file()) total += it->file_size();
  }
  return total;
}

bool is_not_found(const BatchManager& m, const std::string& id) {
  auto s = m.status(id);
  return !s && s.error().code == ErrorCode::not_found;
}

TEST(BatchDisk, ExpiryRemovesFinishedFailedAndCancelledButNotUnfinished) {
  const std::string dir = temp_dir("expiry");
  FakeRenderer renderer;
  renderer.fail_at = 5;
  renderer.delay = 20ms;
  FakeSceneSource scenes;
  BatchLimits limits;
  limits.ttl_s = 1;
  BatchManager m(dir, renderer, scenes, limits);
  auto cancelled = m.create(body_of({1}));  // cancelled while queued, before start
  ASSERT_TRUE(cancelled);
  ASSERT_TRUE(m.cancel(*cancelled));
  ASSERT_TRUE(m.start());
  auto done = m.create(body_of({0}));
  auto failed = m.create(body_of({5}));
  auto running = m.create(body_of(range_of(100, 400)));  // 8 s at 20 ms a frame
  auto queued = m.create(body_of({50}));
  ASSERT_TRUE(done && failed && running && queued);
  ASSERT_TRUE(wait_until([&] { return finished(m, *done) && finished(m, *failed); }));
  EXPECT_EQ(state_of(m, *failed), BatchState::failed);
  // Finished ones go about a second after they finished; the runner removes them between
  // the frames of the batch it is rendering.
  ASSERT_TRUE(wait_until(
      [&] {
        return !fs::exists(batch_dir(dir, *done)) && !fs::exists(batch_dir(dir, *failed)) &&
               !fs::exists(batch_dir(dir, *cancelled));
      },
      5s));
  for (const auto& id : {*done, *failed, *cancelled}) EXPECT_TRUE(is_not_found(m, id)) << id;
  EXPECT_EQ(state_of(m, *running), BatchState::running);
  EXPECT_LT(m.status(*running)->frames_done, 400u);
  EXPECT_EQ(state_of(m, *queued), BatchState::queued);
  EXPECT_TRUE(fs::exists(batch_dir(dir, *running) / "spec.json"));
  EXPECT_TRUE(fs::exists(batch_dir(dir, *queued) / "spec.json"));
  // Once finished they expire too.
  ASSERT_TRUE(m.cancel(*running));
  ASSERT_TRUE(wait_until([&] { return finished(m, *queued); }));
  EXPECT_EQ(state_of(m, *queued), BatchState::done);
  ASSERT_TRUE(wait_until(
      [&] { return !fs::exists(batch_dir(dir, *running)) && !fs::exists(batch_dir(dir, *queued)); },
      5s));
  EXPECT_TRUE(is_not_found(m, *queued));
  // The renamed folders are deleted right after.
  EXPECT_TRUE(wait_until(
      [&] { return m.disk_bytes() == 0 && bytes_under(fs::path(dir) / "batches") == 0; }));
}

TEST(BatchDisk, BatchesExpiredWhileStoppedGoAtStartAndZeroKeepsThem) {
  const std::string dir = temp_dir("expiry_start");
  FakeSceneSource scenes;
  std::string old_id, new_id;
  {
    FakeRenderer r;
    BatchManager m(dir, r, scenes);
    ASSERT_TRUE(m.start());
    old_id = *m.create(make_body(2));
    new_id = *m.create(make_body(2));
    ASSERT_TRUE(wait_until([&] { return finished(m, old_id) && finished(m, new_id); }));
  }
  // The TTL counts from the state marker's mtime: this one finished two days ago.
  const fs::path marker = batch_dir(dir, old_id) / "state";
  ASSERT_EQ(as_text(*terrell::testing::read_file(marker.string())).rfind("done\n", 0), 0u);
  fs::last_write_time(marker, fs::file_time_type::clock::now() - 48h);
  {
    // ttl 0: kept.
    FakeRenderer r;
    BatchLimits keep;
    keep.ttl_s = 0;
    BatchManager m(dir, r, scenes, keep);
    ASSERT_TRUE(m.start());
    std::this_thread::sleep_for(100ms);
    EXPECT_EQ(state_of(m, old_id), BatchState::done);
    EXPECT_TRUE(fs::exists(batch_dir(dir, old_id)));
  }
  FakeRenderer r;
  BatchManager m(dir, r, scenes);  // the default: 24 h
  ASSERT_TRUE(m.start());
  EXPECT_TRUE(is_not_found(m, old_id));
  ASSERT_TRUE(wait_until([&] { return !fs::exists(batch_dir(dir, old_id)); }, 5s));
  EXPECT_EQ(state_of(m, new_id), BatchState::done);
  EXPECT_TRUE(wait_until([&] { return m.disk_bytes() == bytes_under(fs::path(dir) / "batches"); }));
  EXPECT_GT(m.disk_bytes(), 0u);
  EXPECT_TRUE(r.render_counts().empty());
}

TEST(BatchDisk, ListShowsAnOwnersBatchesNewestFirstFromMemoryAndDisk) {
  const std::string dir = temp_dir("list");
  FakeSceneSource scenes;
  std::vector<std::string> alice;
  std::string bob;
  {
    FakeRenderer r;
    BatchManager m(dir, r, scenes);
    ASSERT_TRUE(m.start());
    for (int i = 0; i < 3; ++i) {
      alice.push_back(*m.create(make_body(1), "alice"));
      std::this_thread::sleep_for(2ms);  // distinct creation times
    }
    bob = *m.create(make_body(1), "bob");
    ASSERT_TRUE(wait_until([&] {
      return finished(m, alice[0]) && finished(m, alice[1]) && finished(m, alice[2]) &&
             finished(m, bob);
    }));
    const auto live = m.list("alice", 100);
    ASSERT_EQ(live.size(), 3u);
    EXPECT_EQ(live[0].id, alice[2]);
    EXPECT_EQ(live[2].id, alice[0]);
  }
  // After a restart the finished batches are on disk only: the list loads them.
  FakeRenderer r;
  BatchManager m(dir, r, scenes);
  ASSERT_TRUE(m.start());
  const auto listed = m.list("alice", 100);
  ASSERT_EQ(listed.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(listed[i].id, alice[2 - i]);
    EXPECT_EQ(listed[i].owner, "alice");
    EXPECT_EQ(listed[i].state, BatchState::done);
    EXPECT_EQ(listed[i].frames_done, 1u);
  }
  const auto two = m.list("alice", 2);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].id, alice[2]);
  ASSERT_EQ(m.list("bob", 100).size(), 1u);
  EXPECT_EQ(m.list("bob", 100)[0].id, bob);
  EXPECT_TRUE(m.list("", 100).empty());
  ASSERT_TRUE(m.remove(alice[1]));
  const auto after = m.list("alice", 100);
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[0].id, alice[2]);
  EXPECT_EQ(after[1].id, alice[0]);
}

TEST(BatchDisk, DeleteOfAFinishedOrQueuedBatchRemovesItsFolder) {
  const std::string dir = temp_dir("delete_finished");
  FakeSceneSource scenes;
  std::string kept, unloaded;
  {
    FakeRenderer r;
    BatchManager m(dir, r, scenes);
    ASSERT_TRUE(m.start());
    auto id = m.create(make_body(3));
    kept = *m.create(make_body(1));
    unloaded = *m.create(make_body(2));
    ASSERT_TRUE(id);
    ASSERT_TRUE(wait_until([&] { return m.batches_pending() == 0; }));
    ASSERT_TRUE(m.archive(*id));
    EXPECT_EQ(m.disk_bytes(), bytes_under(fs::path(dir) / "batches"));
    ASSERT_TRUE(m.remove(*id));
    EXPECT_FALSE(fs::exists(batch_dir(dir, *id)));
    EXPECT_FALSE(fs::exists(fs::path(dir) / "batches" / (*id + ".del")));
    EXPECT_TRUE(is_not_found(m, *id));
    std::string type;
    EXPECT_EQ(m.frame(*id, 0, &type).error().code, ErrorCode::not_found);
    EXPECT_EQ(m.remove(*id).error().code, ErrorCode::not_found);
    // What is left is counted exactly: the removed batch's bytes, archive included, went back.
    EXPECT_EQ(m.disk_bytes(), bytes_under(fs::path(dir) / "batches"));
  }
  FakeRenderer r;
  BatchManager m(dir, r, scenes);  // never started: a queued batch
  auto queued = m.create(make_body(2));
  ASSERT_TRUE(queued);
  ASSERT_TRUE(m.remove(*queued));
  EXPECT_FALSE(fs::exists(batch_dir(dir, *queued)));
  EXPECT_EQ(m.batches_pending(), 0u);
  ASSERT_TRUE(m.start());
  // A finished batch not loaded since the restart goes without being loaded.
  ASSERT_TRUE(m.remove(unloaded));
  EXPECT_FALSE(fs::exists(batch_dir(dir, unloaded)));
  EXPECT_EQ(state_of(m, kept), BatchState::done);
  std::this_thread::sleep_for(50ms);
  EXPECT_TRUE(r.render_counts().empty());
  EXPECT_EQ(m.disk_bytes(), bytes_under(fs::path(dir) / "batches"));
}

TEST(BatchDisk, DeleteOfARunningBatchRemovesItAfterTheRunnerLetsGo) {
  const std::string dir = temp_dir("delete_running");
  FakeRenderer renderer;
  renderer.block_at = 2;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());
  auto id = m.create(make_body(10));
  ASSERT_TRUE(id);
  ASSERT_TRUE(renderer.wait_blocked());
  ASSERT_TRUE(m.remove(*id));
  // Gone for clients at once; on disk until the frame in progress is finished.
  EXPECT_TRUE(is_not_found(m, *id));
  EXPECT_EQ(m.remove(*id).error().code, ErrorCode::not_found);
  std::this_thread::sleep_for(100ms);
  EXPECT_TRUE(fs::exists(batch_dir(dir, *id) / "frames" / "frame_000001.png"));
  EXPECT_EQ(as_text(*terrell::testing::read_file((batch_dir(dir, *id) / "state").string())),
            "deleted\n");
  renderer.release();
  ASSERT_TRUE(wait_until([&] { return !fs::exists(batch_dir(dir, *id)); }));
  EXPECT_EQ(m.batches_pending(), 0u);
  EXPECT_EQ(renderer.render_counts().size(), 3u);  // frames 0, 1 and the one in progress
  EXPECT_TRUE(is_not_found(m, *id));
  ASSERT_TRUE(wait_until([&] { return m.disk_bytes() == 0; }));
  // The runner goes on with the next batch.
  auto next = m.create(body_of({2}));
  ASSERT_TRUE(next);
  ASSERT_TRUE(wait_until([&] { return finished(m, *next); }));
  EXPECT_EQ(state_of(m, *next), BatchState::done);
}

TEST(BatchDisk, DeletedMarkerLeftByAStopIsRemovedAtStartNotResumed) {
  const std::string dir = temp_dir("delete_marker");
  FakeSceneSource scenes;
  std::string id;
  {
    FakeRenderer r;
    BatchManager m(dir, r, scenes);  // never started
    id = *m.create(make_body(3));
  }
  // What a DELETE of a running batch leaves if the server stops before the runner lets go.
  std::ofstream(batch_dir(dir, id) / "state") << "deleted\n";
  fs::create_directories(fs::path(dir) / "batches" / "b-0123.del" / "frames");  // half removed
  FakeRenderer r;
  BatchManager m(dir, r, scenes);
  ASSERT_TRUE(m.start());
  EXPECT_FALSE(fs::exists(batch_dir(dir, id)));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "batches" / "b-0123.del"));
  EXPECT_TRUE(is_not_found(m, id));
  std::this_thread::sleep_for(50ms);
  EXPECT_TRUE(r.render_counts().empty());
  EXPECT_EQ(m.disk_bytes(), 0u);
}

TEST(BatchDisk, QuotaRefusesANewBatchBeforeWritingAnything) {
  const std::string dir = temp_dir("quota_create");
  FakeRenderer renderer;
  FakeSceneSource scenes;
  {
    BatchLimits tiny;
    tiny.max_disk_bytes = 100;
    BatchManager m(dir, renderer, scenes, tiny);
    ASSERT_TRUE(m.start());
    auto id = m.create(make_body(2));
    ASSERT_FALSE(id);
    EXPECT_EQ(id.error().code, ErrorCode::insufficient_storage);
    EXPECT_NE(id.error().message.find("quota"), std::string::npos) << id.error().message;
    EXPECT_EQ(id.error().message.find(dir), std::string::npos) << id.error().message;
    EXPECT_TRUE(fs::is_empty(fs::path(dir) / "batches"));
    EXPECT_EQ(m.disk_bytes(), 0u);
  }
  {
    // The file system's free space is below the reserve.
    BatchLimits reserve;
    reserve.min_free_bytes = 1ull << 62;
    BatchManager m(dir, renderer, scenes, reserve);
    ASSERT_TRUE(m.start());
    auto id = m.create(make_body(2));
    ASSERT_FALSE(id);
    EXPECT_EQ(id.error().code, ErrorCode::insufficient_storage);
    EXPECT_NE(id.error().message.find("free"), std::string::npos) << id.error().message;
    EXPECT_TRUE(fs::is_empty(fs::path(dir) / "batches"));
  }
  std::uint64_t one = 0;
  {
    BatchManager m(dir, renderer, scenes);  // not started: the batch stays queued
    ASSERT_TRUE(m.create(make_body(2)));
    one = m.disk_bytes();
    EXPECT_GT(one, 0u);
    EXPECT_EQ(one, bytes_under(fs::path(dir) / "batches"));
  }
  // Room for one and a half: start() counts the first, the second is refused.
  BatchLimits room;
  room.max_disk_bytes = one + one / 2;
  BatchManager m(dir, renderer, scenes, room);
  ASSERT_TRUE(m.start());
  EXPECT_EQ(m.disk_bytes(), one);
  auto second = m.create(make_body(2));
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, ErrorCode::insufficient_storage);
  std::size_t folders = 0;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "batches")) {
    (void)e;
    ++folders;
  }
  EXPECT_EQ(folders, 1u);
}

TEST(BatchDisk, AFrameThatWouldPassTheQuotaFailsTheBatchAndKeepsFinishedFrames) {
  const std::string dir = temp_dir("quota_frame");
  FakeSceneSource scenes;
  std::string id;
  std::uint64_t stored = 0;
  {
    FakeRenderer r;
    BatchManager m(dir, r, scenes);  // not started
    id = *m.create(make_body(6));
    stored = m.disk_bytes();
  }
  // A frame is its ~10 KB image plus ~300 bytes of timings: room for two, not three.
  FakeRenderer renderer;
  renderer.pad = 10000;
  BatchLimits limits;
  limits.max_disk_bytes = stored + 2 * 10400 + 5000;
  BatchManager m(dir, renderer, scenes, limits);
  ASSERT_TRUE(m.start());
  ASSERT_TRUE(wait_until([&] { return finished(m, id); }));
  auto s = m.status(id);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state, BatchState::failed);
  EXPECT_EQ(s->frames_done, 2u);
  EXPECT_NE(s->error.find("batch " + id + ", frame 2: cannot write"), std::string::npos)
      << s->error;
  EXPECT_NE(s->error.find("quota"), std::string::npos) << s->error;
  EXPECT_EQ(s->error.find(dir), std::string::npos) << s->error;
  std::string type;
  for (std::size_t n : {0u, 1u}) {
    auto f = m.frame(id, n, &type);
    ASSERT_TRUE(f) << n;
    EXPECT_EQ(f->size(),
              payload(static_cast<int>(n), -0.01 * static_cast<double>(n)).size() + 10000);
  }
  EXPECT_FALSE(fs::exists(batch_dir(dir, id) / "frames" / "frame_000002.png"));
  EXPECT_FALSE(fs::exists(batch_dir(dir, id) / "frames" / "frame_000002.json"));
  EXPECT_LE(m.disk_bytes(), limits.max_disk_bytes);
  EXPECT_EQ(m.disk_bytes(), bytes_under(fs::path(dir) / "batches"));
  // The archive needs no disk: the finished frames can be fetched as one file at the quota.
  auto tar = m.archive(id);
  ASSERT_TRUE(tar) << tar.error().message;
  const auto members = read_tar(*tar);
  ASSERT_EQ(members.size(), 3u);
  EXPECT_EQ(members[0].name, "frame_000000.png");
  EXPECT_EQ(members[1].name, "frame_000001.png");
  EXPECT_EQ(members[2].name, "timings.json");
  EXPECT_EQ(m.disk_bytes(), bytes_under(fs::path(dir) / "batches"));
}

TEST(BatchDisk, ByteCountsInTheMarkersMatchTheDiskAfterARestart) {
  const std::string dir = temp_dir("marker_bytes");
  FakeSceneSource scenes;
  {
    FakeRenderer r;
    r.fail_at = 7;
    r.block_at = 12;
    r.pad = 3000;
    BatchManager m(dir, r, scenes);
    ASSERT_TRUE(m.start());
    auto done = m.create(body_of({0, 1, 2}));
    auto failed = m.create(body_of({5, 6, 7, 8}));
    auto cancelled = m.create(body_of({10, 11, 12, 13}));
    ASSERT_TRUE(done && failed && cancelled);
    ASSERT_TRUE(r.wait_blocked());
    // Cancelled while frame 12 renders: that frame still lands after the marker.
    ASSERT_TRUE(m.cancel(*cancelled));
    r.release();
    ASSERT_TRUE(wait_until([&] { return m.batches_pending() == 0; }));
    ASSERT_TRUE(m.archive(*done));
    EXPECT_TRUE(fs::exists(batch_dir(dir, *cancelled) / "frames" / "frame_000002.png"));
    EXPECT_EQ(state_of(m, *failed), BatchState::failed);
    EXPECT_EQ(m.disk_bytes(), bytes_under(fs::path(dir) / "batches"));
  }
  FakeRenderer r;
  BatchManager m(dir, r, scenes);
  ASSERT_TRUE(m.start());
  EXPECT_EQ(m.disk_bytes(), bytes_under(fs::path(dir) / "batches"));
}

TEST(BatchDisk, DeletesRacingReadersAndTheRunnerLeaveNothingBehind) {
  const std::string dir = temp_dir("delete_race");
  FakeRenderer renderer;
  renderer.delay = 2ms;
  FakeSceneSource scenes;
  BatchManager m(dir, renderer, scenes);
  ASSERT_TRUE(m.start());
  std::vector<std::string> ids;
  for (int i = 0; i < 24; ++i) {
    auto id = m.create(make_body(4));
    ASSERT_TRUE(id);
    ids.push_back(*id);
  }
  std::atomic<bool> stop{false};
  std::vector<std::thread> readers;
  for (int t = 0; t < 4; ++t) {
    readers.emplace_back([&, t] {
      for (std::size_t k = static_cast<std::size_t>(t); !stop; ++k) {
        const std::string& id = ids[k % ids.size()];
        std::string type;
        (void)m.status(id);
        (void)m.frame(id, k % 4, &type);
        if (k % 7 == 0) (void)m.archive(id);
      }
    });
  }
  // Deleted while queued, running or done, in an order unrelated to the runner's.
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::string& id = ids[(i * 5) % ids.size()];
    auto st = m.remove(id);
    EXPECT_TRUE(st) << id << ": " << st.error().message;
    EXPECT_TRUE(is_not_found(m, id)) << id;
    std::this_thread::sleep_for(3ms);
  }
  stop = true;
  for (auto& t : readers) t.join();
  for (const auto& id : ids) EXPECT_TRUE(is_not_found(m, id)) << id;
  ASSERT_TRUE(wait_until([&] { return m.batches_pending() == 0; }));
  const bool emptied =
      wait_until([&] { return fs::is_empty(fs::path(dir) / "batches") && m.disk_bytes() == 0; });
  EXPECT_TRUE(emptied) << m.disk_bytes();
  if (!emptied) {
    for (const auto& e : fs::recursive_directory_iterator(fs::path(dir) / "batches")) {
      ADD_FAILURE() << "left: " << e.path().string();
    }
  }
}

// Copies a finished batch's folder under a new id (the spec names its id).
void clone_batch(const fs::path& from, const fs::path& to, const std::string& from_id,
                 const std::string& to_id) {
  fs::copy(from, to, fs::copy_options::recursive);
  std::string spec = as_text(*terrell::testing::read_file((to / "spec.json").string()));
  spec.replace(spec.find(from_id), from_id.size(), to_id);
  std::ofstream(to / "spec.json", std::ios::trunc) << spec;
}

TEST(BatchDisk, StartUpReadsOnlyTheStateMarkerOfFinishedBatches) {
  const std::string dir = temp_dir("lazy_start");
  FakeSceneSource scenes;
  std::string garbage, edited, old_format, unfinished;
  {
    FakeRenderer r;
    BatchManager m(dir, r, scenes);
    ASSERT_TRUE(m.start());
    garbage = *m.create(make_body(3));
    edited = *m.create(make_body(3));
    old_format = *m.create(make_body(3));
    ASSERT_TRUE(wait_until([&] { return m.batches_pending() == 0; }));
    m.stop();
    unfinished = *m.create(make_body(2));  // queued, never run
  }
  constexpr int kClones = 500;
  for (int i = 0; i < kClones; ++i) {
    char id[40];
    std::snprintf(id, sizeof id, "b-%032x", i);
    clone_batch(batch_dir(dir, edited), batch_dir(dir, id), edited, id);
  }
  // Garbage of the same size: the byte count in its marker stays right.
  const fs::path garbage_spec = batch_dir(dir, garbage) / "spec.json";
  const auto spec_size = static_cast<std::size_t>(fs::file_size(garbage_spec));
  std::ofstream(garbage_spec, std::ios::trunc) << std::string(spec_size, '#');
  fs::remove(batch_dir(dir, old_format) / "state");  // done before markers existed

  FakeRenderer r;
  BatchManager m(dir, r, scenes);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(m.start());
  const double start_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ disk ] BatchManager::start() with %d finished batches: %.3f s\n", kClones + 3,
              start_s);
  EXPECT_LT(start_s, 5.0);
  // The unfinished one resumed; once it is done nothing writes, and the counts taken from the
  // markers match the disk.
  ASSERT_TRUE(wait_until([&] { return finished(m, unfinished); }));
  EXPECT_EQ(state_of(m, unfinished), BatchState::done);
  EXPECT_EQ(m.disk_bytes(), bytes_under(fs::path(dir) / "batches"));
  // The spec is read on first access, not at start: an edit made after start() shows.
  {
    const fs::path spec_path = batch_dir(dir, edited) / "spec.json";
    auto spec = nlohmann::json::parse(as_text(*terrell::testing::read_file(spec_path.string())));
    spec["frames"].erase(spec["frames"].size() - 1);
    spec["frames_total"] = 2;
    std::ofstream(spec_path, std::ios::trunc) << spec.dump();
  }
  auto s = m.status(edited);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->frames_total, 2u);
  // A damaged spec fails only its own batch, on access.
  auto g = m.status(garbage);
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().code, ErrorCode::io);
  char clone[40];
  std::snprintf(clone, sizeof clone, "b-%032x", kClones - 1);
  s = m.status(clone);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state, BatchState::done);
  EXPECT_EQ(s->frames_done, 3u);
  // A done batch without a marker was loaded and got one.
  EXPECT_EQ(as_text(*terrell::testing::read_file((batch_dir(dir, old_format) / "state").string()))
                .rfind("done\nbytes ", 0),
            0u);
  EXPECT_EQ(r.render_counts(), (std::map<int, int>{{0, 1}, {1, 1}}));
}

// ---- the batch CLI's shards ---------------------------------------------------------------

TEST(BatchCli, ParseShard) {
  auto s = parse_shard("2/5");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->index, 2);
  EXPECT_EQ(s->count, 5);
  ASSERT_TRUE(parse_shard("0/1"));
  ASSERT_TRUE(parse_shard("99/100"));
  for (const std::string bad :
       {"3/2", "2/2", "a/b", "0/0", "1", "", "/", "1/", "/2", "-1/2", "1/-2", "1/2/3", " 1/2",
        "1/2 ", "+1/2", "1.0/2", "0x1/2", "1/99999999999"}) {
    SCOPED_TRACE(bad);
    auto r = parse_shard(bad);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
    EXPECT_NE(r.error().message.find("--shard"), std::string::npos);
  }
}

TEST(BatchCli, ShardsPartitionTheFrames) {
  for (int count = 1; count <= 7; ++count) {
    std::vector<int> owners(50, 0);
    for (int index = 0; index < count; ++index) {
      for (std::size_t k = 0; k < owners.size(); ++k) {
        if (in_shard(k, Shard{index, count})) ++owners[k];
      }
    }
    for (int o : owners) EXPECT_EQ(o, 1);
  }
  EXPECT_TRUE(in_shard(7, Shard{2, 5}));
  EXPECT_FALSE(in_shard(8, Shard{2, 5}));
}

TEST(BatchCli, BadArgumentsExitWith2) {
  std::vector<std::vector<std::string>> cases = {
      {"terrell", "batch"},            // no FILE
      {"terrell", "batch", "f.json"},  // no --out
      {"terrell", "batch", "f.json", "--out", "d", "--shard", "3/2"},
      {"terrell", "batch", "f.json", "--out", "d", "--shard", "a/b"},
      {"terrell", "batch", "f.json", "--out", "d", "--shard", "0/0"},
      {"terrell", "batch", "f.json", "--out", "d", "--frobnicate", "1"},
      {"terrell", "batch", "f.json", "g.json", "--out", "d"},
      {"terrell", "batch", "f.json", "--out"},
      {"terrell", "batch", "f.json", "--out", "d", "--backend", "vulkan"},
      {"terrell", "batch", "f.json", "--out", "d", "--egl-device", "-1"},
  };
  for (auto& args : cases) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    EXPECT_EQ(run_batch_cli(static_cast<int>(argv.size()), argv.data(), 2), 2) << args.back();
  }
}

TEST(BatchCli, UnreadableFileExitsWith3) {
  std::vector<std::string> args = {"terrell", "batch", "/nonexistent/batch.json", "--out",
                                   temp_dir("cli_missing")};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  EXPECT_EQ(run_batch_cli(static_cast<int>(argv.size()), argv.data(), 2), 3);
}

}  // namespace
}  // namespace terrell::service
