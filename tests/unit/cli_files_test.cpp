// Terrell service: the files the command line reads and writes. A scene is read as exactly the
// files its glTF names (service/scene_files.h), each through read_regular_file, which neither
// blocks nor reads without bound (service/file_io.h); the output format comes from --out's name
// (service/output_file.h); long runs report progress (service/progress.h).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "renderer/scene/loader.h"
#include "service/file_io.h"
#include "service/output_file.h"
#include "service/progress.h"
#include "service/scene_files.h"
#include "tests/support/test_support.h"
#include "tests/support/triangle_scene.h"

namespace terrell::service {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using terrell::testing::triangle_bytes;
using terrell::testing::triangle_glb;
using terrell::testing::triangle_gltf;

std::string fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(terrell::testing::output_dir()) / "cli_files" / name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir.string();
}

void write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

// triangle_gltf with images named by `images`.
json triangle_with_images(const std::string& buffer, const std::vector<std::string>& images) {
  json doc = terrell::testing::triangle_gltf(buffer);
  for (const std::string& uri : images) doc["images"].push_back({{"uri", uri}});
  return doc;
}

// The reader of read_scene_files that records every path it is asked to open.
struct CountingReader {
  std::vector<std::string> opened;
  FileReader reader() {
    return [this](const fs::path& p, std::uint64_t max) {
      opened.push_back(p.filename().string());
      return read_regular_file(p, max);
    };
  }
};

// Runs `f` with a 10 s watchdog. A call that blocks on the FIFO `fifo` fails the test and is
// then released by opening the FIFO's other end, so a regression fails instead of hanging.
template <class F>
void without_blocking(const fs::path& fifo, F f) {
  auto done = std::async(std::launch::async, f);
  if (done.wait_for(std::chrono::seconds(10)) == std::future_status::ready) return;
  ADD_FAILURE() << "blocked on " << fifo;
  const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
  if (fd >= 0) ::close(fd);
  done.wait();
}

TEST(ReadRegularFile, ReadsTheWholeFileAndRefusesWhatIsOverTheLimit) {
  const fs::path file = fs::path(fresh_dir("whole")) / "a.bin";
  write(file, std::string(100, 'x') + "end");
  auto r = read_regular_file(file, 103);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(std::string(r->begin(), r->end()), std::string(100, 'x') + "end");
  auto over = read_regular_file(file, 102);
  ASSERT_FALSE(over.has_value());
  EXPECT_EQ(over.error().code, ErrorCode::limit_exceeded);
  EXPECT_NE(over.error().message.find("103 bytes"), std::string::npos) << over.error().message;
  auto missing = read_regular_file(file.parent_path() / "nope.bin", 1000);
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::not_found);
  write(file, "");
  auto empty = read_regular_file(file, 1000);
  ASSERT_TRUE(empty.has_value());
  EXPECT_TRUE(empty->empty());
}

TEST(ReadRegularFile, RefusesFifosDevicesAndFoldersWithoutBlocking) {
  const fs::path dir = fresh_dir("special");
  const fs::path fifo = dir / "pipe.bin";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0) << std::strerror(errno);
  without_blocking(fifo, [&] {
    auto r = read_regular_file(fifo, 1 << 20);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::io);
    EXPECT_NE(r.error().message.find("a FIFO"), std::string::npos) << r.error().message;
  });
  for (const char* device : {"/dev/zero", "/dev/null", "/dev/tty"}) {
    if (!fs::exists(device)) continue;
    auto r = read_regular_file(device, 1 << 20);
    ASSERT_FALSE(r.has_value()) << device;
    EXPECT_NE(r.error().message.find("a device"), std::string::npos) << r.error().message;
  }
  auto folder = read_regular_file(dir, 1 << 20);
  ASSERT_FALSE(folder.has_value());
  EXPECT_NE(folder.error().message.find("a folder"), std::string::npos);
}

TEST(ReadRegularFile, RefusesPseudoFilesThatReportSizeZero) {
  // procfs and sysfs files are "regular" with st_size 0; some block (/proc/kmsg), all are made
  // up on read. They are refused by the file system they are on, before any read.
  int checked = 0;
  for (const char* pseudo :
       {"/proc/self/status", "/proc/self/stat", "/proc/kmsg",
        "/sys/kernel/mm/transparent_hugepage/enabled", "/sys/devices/system/cpu/online"}) {
    struct stat st {};
    if (::stat(pseudo, &st) != 0 || !S_ISREG(st.st_mode)) continue;
    ++checked;
    auto r = read_regular_file(pseudo, 1 << 20);
    ASSERT_FALSE(r.has_value()) << pseudo << " was read";
    EXPECT_NE(r.error().message.find("kernel's"), std::string::npos)
        << pseudo << ": " << r.error().message;
  }
  if (checked == 0) GTEST_SKIP() << "neither /proc nor /sys is mounted here: nothing to try";
}

TEST(SceneFiles, AGlbNextToALargeFileOpensNothingElse) {
  const fs::path dir = fresh_dir("busy");
  write(dir / "model.glb", triangle_glb());
  {
    // 600 MB of someone's video (sparse: no disk used), a FIFO nobody writes, other files.
    std::ofstream(dir / "video.mp4");
    fs::resize_file(dir / "video.mp4", 600u << 20);
  }
  ASSERT_EQ(::mkfifo((dir / "pipe").c_str(), 0644), 0);
  write(dir / "notes.txt", "hello");
  write(dir / "sub" / "other.gltf", "{}");
  CountingReader counting;
  without_blocking(dir / "pipe", [&] {
    auto files = read_scene_files((dir / "model.glb").string(), 512u << 20, counting.reader());
    ASSERT_TRUE(files.has_value()) << files.error().message;
    EXPECT_EQ(files->files.size(), 1u);
    scene::LoadOptions lo;
    lo.main_file = files->main_file;
    auto loaded = scene::load_gltf(files->files, lo);
    ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
    EXPECT_EQ(loaded->stats.triangles, 1u);
  });
  EXPECT_EQ(counting.opened, std::vector<std::string>{"model.glb"});
}

TEST(SceneFiles, AGltfReadsExactlyTheFilesItsUrisName) {
  const fs::path dir = fresh_dir("named");
  write(
      dir / "scene.gltf",
      triangle_with_images("geo%20metry.bin", {"textures/wall.png", "./textures/wall.png"}).dump());
  write(dir / "geo metry.bin", triangle_bytes());
  write(dir / "textures" / "wall.png", "not decoded here");
  write(dir / "textures" / "unused.png", "x");
  write(dir / "big.bin", std::string(1 << 20, 'z'));
  CountingReader counting;
  auto files = read_scene_files((dir / "scene.gltf").string(), 512u << 20, counting.reader());
  ASSERT_TRUE(files.has_value()) << files.error().message;
  // Each named file once (the image is named twice), nothing unnamed.
  EXPECT_EQ(counting.opened, (std::vector<std::string>{"scene.gltf", "geo metry.bin", "wall.png"}));
  EXPECT_EQ(files->files.count("geo metry.bin"), 1u);
  EXPECT_EQ(files->files.count("textures/wall.png"), 1u);
  EXPECT_EQ(files->files.size(), 3u);
}

TEST(SceneFiles, AMissingBufferIsNamedByItsUri) {
  const fs::path dir = fresh_dir("missing");
  write(dir / "scene.gltf", triangle_gltf("Box0.bin").dump());
  auto files = read_scene_files((dir / "scene.gltf").string());
  ASSERT_FALSE(files.has_value());
  EXPECT_EQ(files.error().code, ErrorCode::not_found);
  EXPECT_EQ(files.error().field, "buffers[0].uri");
  EXPECT_NE(files.error().message.find("buffers[0].uri 'Box0.bin'"), std::string::npos)
      << files.error().message;
  EXPECT_NE(files.error().message.find("does not exist"), std::string::npos);
}

TEST(SceneFiles, SpecialFilesNamedByTheSceneAreRefusedWithoutBlocking) {
  const fs::path dir = fresh_dir("special_named");
  ASSERT_EQ(::mkfifo((dir / "pipe.bin").c_str(), 0644), 0);
  write(dir / "fifo.gltf", triangle_gltf("pipe.bin").dump());
  without_blocking(dir / "pipe.bin", [&] {
    auto files = read_scene_files((dir / "fifo.gltf").string());
    ASSERT_FALSE(files.has_value());
    EXPECT_EQ(files.error().code, ErrorCode::io);
    EXPECT_NE(files.error().message.find("buffers[0].uri 'pipe.bin'"), std::string::npos)
        << files.error().message;
  });
  // A link that leads out of the scene's folder (to a procfs file, or a file beside the folder).
  write(dir.parent_path() / "outside.bin", triangle_bytes());
  fs::create_symlink("/proc/self/status", dir / "proc.bin");
  fs::create_symlink(dir.parent_path() / "outside.bin", dir / "out.bin");
  for (const char* link : {"proc.bin", "out.bin"}) {
    write(dir / "link.gltf", triangle_gltf(link).dump());
    auto files = read_scene_files((dir / "link.gltf").string());
    ASSERT_FALSE(files.has_value()) << link;
    EXPECT_NE(files.error().message.find("leads out of the scene's folder"), std::string::npos)
        << files.error().message;
  }
  // A link inside the folder is followed.
  write(dir / "real.bin", triangle_bytes());
  fs::create_symlink("real.bin", dir / "alias.bin");
  write(dir / "alias.gltf", triangle_gltf("alias.bin").dump());
  EXPECT_TRUE(read_scene_files((dir / "alias.gltf").string()).has_value());
}

TEST(SceneFiles, TheSumOfTheFilesIsBounded) {
  const fs::path dir = fresh_dir("bounded");
  write(dir / "scene.gltf", triangle_gltf("geo.bin").dump());
  write(dir / "geo.bin", triangle_bytes());
  const auto main_bytes = fs::file_size(dir / "scene.gltf");
  EXPECT_TRUE(read_scene_files((dir / "scene.gltf").string(), main_bytes + 36).has_value());
  auto over = read_scene_files((dir / "scene.gltf").string(), main_bytes + 35);
  ASSERT_FALSE(over.has_value());
  EXPECT_EQ(over.error().code, ErrorCode::limit_exceeded);
  EXPECT_NE(over.error().message.find("buffers[0].uri"), std::string::npos);
  auto not_gltf = read_scene_files((dir / "geo.bin").string());
  ASSERT_FALSE(not_gltf.has_value());
  EXPECT_EQ(not_gltf.error().code, ErrorCode::invalid_argument);
}

TEST(OutputFile, TheFormatFollowsTheExtension) {
  using api::ImageFormat;
  struct Case {
    std::string out;
    std::optional<ImageFormat> given;
    std::optional<ImageFormat> expected;  // none: refused
  };
  const std::vector<Case> cases = {
      {"frame.exr", std::nullopt, ImageFormat::exr},
      {"FRAME.EXR", std::nullopt, ImageFormat::exr},
      {"frame.png", std::nullopt, ImageFormat::png},
      {"frame.exr", ImageFormat::exr, ImageFormat::exr},
      {"frame.exr", ImageFormat::png, std::nullopt},
      {"frame.png", ImageFormat::exr, std::nullopt},
      {"frame.jpg", std::nullopt, std::nullopt},
      {"frame.tiff", ImageFormat::png, std::nullopt},
      {"/dev/stdout", std::nullopt, ImageFormat::png},
      {"/dev/stdout", ImageFormat::exr, ImageFormat::exr},
      {"frame.bin", ImageFormat::exr, ImageFormat::exr},
  };
  for (const Case& c : cases) {
    auto r = output_format(c.out, c.given);
    ASSERT_EQ(r.has_value(), c.expected.has_value()) << c.out;
    if (r) {
      EXPECT_EQ(*r, *c.expected) << c.out;
    } else {
      EXPECT_EQ(r.error().code, ErrorCode::invalid_argument) << c.out;
      EXPECT_NE(r.error().message.find(c.out), std::string::npos) << r.error().message;
    }
  }
}

TEST(OutputFile, AnUnwritablePlaceIsAnIoErrorBeforeAnyRender) {
  const fs::path dir = fresh_dir("out");
  write(dir / "plain", "x");
  EXPECT_TRUE(check_output_path((dir / "frame.png").string()).has_value());
  EXPECT_TRUE(check_output_path("frame.png").has_value());
  for (const std::string& bad : {dir.string(), dir.string() + "/", (dir / "no" / "x.png").string(),
                                 (dir / "plain" / "x.png").string()}) {
    auto st = check_output_path(bad);
    ASSERT_FALSE(st.has_value()) << bad;
    EXPECT_EQ(st.error().code, ErrorCode::io) << bad;
  }
}

TEST(Progress, ALineSaysFramesRateAndTimeLeft) {
  EXPECT_EQ(Progress::line(0, 48, 0.0, 0), "0/48 frames");
  EXPECT_EQ(Progress::line(12, 48, 4.0, 0), "12/48 frames  3.00 frames/s  0:12 left");
  EXPECT_EQ(Progress::line(12, 48, 4.0, 8), "[##......] 12/48 frames  3.00 frames/s  0:12 left");
  EXPECT_EQ(Progress::line(1, 7201, 1.0, 0), "1/7201 frames  1.00 frames/s  2:00:00 left");
}

TEST(Progress, ALogGetsALineEveryFiveSecondsAndATerminalIsRedrawn) {
  using namespace std::chrono_literals;
  const auto t0 = Progress::Clock::time_point{};
  std::ostringstream log;
  Progress plain(log, false, "terrell batch", 100, t0);
  for (int i = 1; i <= 100; ++i) plain.update(static_cast<std::size_t>(i), t0 + i * 200ms);
  plain.finish();
  // 20 s of frames: a line at 5, 10, 15 s (the end is the caller's summary).
  const std::string text = log.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3) << text;
  EXPECT_NE(text.find("terrell batch: 25/100 frames  5.00 frames/s  0:15 left\n"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find('\r'), std::string::npos);

  std::ostringstream tty;
  Progress bar(tty, true, "terrell batch", 10, t0);
  for (int i = 1; i <= 10; ++i) bar.update(static_cast<std::size_t>(i), t0 + i * 100ms);
  bar.finish();
  const std::string drawn = tty.str();
  // Redrawn in place at most every 200 ms, and the last frame always; cleared at the end.
  EXPECT_EQ(std::count(drawn.begin(), drawn.end(), '\n'), 0);
  EXPECT_EQ(std::count(drawn.begin(), drawn.end(), '\r'), 6) << drawn;
  EXPECT_NE(drawn.find("10/10 frames"), std::string::npos);
}

}  // namespace
}  // namespace terrell::service
