// Terrell service: batches of frames on disk and their runner (see batch_manager.h).
//
// <data-dir>/batches/<id>/
//   request.json             the body as received (BatchBody::source_json)
//   spec.json                what the runner needs, in our own format (no api JSON parser)
//   scene/...                the scene's files (none for the built-in room)
//   frames/frame_000000.png  one per finished frame (written as *.tmp, then renamed)
//   frames/frame_000000.json its timings; written before the image, so a present image
//                            always has them
//   state                    "done", "cancelled", "failed: <reason>" or "deleted", then
//                            "bytes <n>": the sizes of the folder's files other than this one
//                            and the archive. Absent while queued or running. Its mtime is when
//                            the batch finished (the TTL counts from it). start() reads only
//                            this marker (and stats archive.tar) for a finished batch, so a
//                            restart with thousands of them stays fast.
//   archive.tar              written on demand
// A batch folder is written as "<id>.tmp" and renamed, so it is complete or absent. A removed
// batch's folder is first renamed to "<id>.del" (gone from the id's name at once, under the
// manager's lock), then deleted; start() finishes any removal a crash interrupted.
#include "service/batch_manager.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>

#include "api/render_job.h"
#include "api/timings_json.h"

namespace terrell::service {

namespace fs = std::filesystem;
using json = nlohmann::json;           // read
using ojson = nlohmann::ordered_json;  // written (keys in a readable order)

const char* to_string(BatchState state) {
  switch (state) {
    case BatchState::queued: return "queued";
    case BatchState::running: return "running";
    case BatchState::done: return "done";
    case BatchState::failed: return "failed";
    case BatchState::cancelled: return "cancelled";
  }
  return "unknown";
}

namespace {

constexpr int kSpecVersion = 1;
// A batch's environment background image (scene.background.environment), stored once.
constexpr const char* kEnvironmentFile = "environment.bin";
constexpr std::size_t kMaxIdLength = 64;

std::string errno_text(int e) { return std::error_code(e, std::generic_category()).message(); }

// Clients see these messages: they say what failed, never the server's own paths (the log
// gets the path, for the operator).
Error io_error(const std::string& what, const fs::path& path, int e) {
  std::cerr << "terrell: " << what << " '" << path.string() << "': " << errno_text(e) << "\n";
  return make_error(ErrorCode::io, what + ": " + errno_text(e));
}

// ---- files ---------------------------------------------------------------------------------

// Writes the whole file (created or truncated); fsync when `sync`.
Status write_file(const fs::path& path, const void* data, std::size_t size, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return io_error("cannot create", path, errno);
  const auto* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      return io_error("cannot write", path, e);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (sync && ::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    return io_error("cannot write", path, e);
  }
  if (::close(fd) != 0) return io_error("cannot write", path, errno);
  return {};
}

Status write_file(const fs::path& path, const std::string& text, bool sync) {
  return write_file(path, text.data(), text.size(), sync);
}

// Writes to "<path>.tmp" and renames: the file is whole or absent.
Status write_file_atomic(const fs::path& path, const void* data, std::size_t size, bool sync) {
  fs::path tmp = path;
  tmp += ".tmp";
  if (auto st = write_file(tmp, data, size, sync); !st) {
    ::unlink(tmp.c_str());
    return st;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return io_error("cannot rename into", path, e);
  }
  return {};
}

Status write_file_atomic(const fs::path& path, const std::string& text, bool sync) {
  return write_file_atomic(path, text.data(), text.size(), sync);
}

Result<std::vector<std::uint8_t>> read_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT) {
      return make_error(ErrorCode::not_found, "'" + path.filename().string() + "' does not exist");
    }
    return io_error("cannot read", path, e);
  }
  std::vector<std::uint8_t> out;
  std::array<char, 1 << 16> buf;
  for (;;) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      return io_error("cannot read", path, e);
    }
    if (n == 0) break;
    out.insert(out.end(), buf.data(), buf.data() + n);
  }
  ::close(fd);
  return out;
}

Result<std::string> read_text(const fs::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  return std::string(bytes->begin(), bytes->end());
}

// The sizes of the regular files under `dir` (what the quota counts: file sizes, not blocks;
// links are not followed). Walks the folder: used for a folder being removed or an unfinished
// batch, not for every finished batch at start (their markers carry the count).
std::uint64_t folder_bytes(const fs::path& dir) {
  std::uint64_t total = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e;
    if (it->symlink_status(e).type() != fs::file_type::regular) continue;
    const std::uintmax_t size = it->file_size(e);
    if (!e) total += size;
  }
  return total;
}

// The size of one file, 0 when absent.
std::uint64_t file_bytes(const fs::path& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0;
}

// Makes the renames into `dir` durable (best effort).
void sync_dir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// A batch folder's state marker (see the layout above).
enum class Marker { none, done, cancelled, failed, deleted };

struct StateMarker {
  Marker kind = Marker::none;
  std::string reason;                  // when failed
  std::int64_t mtime_ns = 0;           // when the batch finished
  std::optional<std::uint64_t> bytes;  // the folder's files but the marker and the archive
  std::uint64_t own_bytes = 0;         // the marker's size
};

// "<state line>\nbytes <n>\n" (a newline in a reason would end the state line early).
std::string marker_text(std::string state, std::uint64_t bytes) {
  std::replace(state.begin(), state.end(), '\n', ' ');
  std::replace(state.begin(), state.end(), '\r', ' ');
  return state + "\nbytes " + std::to_string(bytes) + "\n";
}

StateMarker read_marker(const fs::path& dir) {
  StateMarker m;
  const fs::path path = dir / "state";
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return m;
  auto text = read_text(path);
  if (!text) return m;
  m.mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  m.own_bytes = text->size();
  if (const std::size_t at = text->find("\nbytes "); at != std::string::npos) {
    char* end = nullptr;
    const unsigned long long n = std::strtoull(text->c_str() + at + 7, &end, 10);
    if (end != text->c_str() + at + 7 && (*end == '\n' || *end == '\0')) m.bytes = n;
    text->resize(at + 1);
  }
  if (text->rfind("done", 0) == 0) {
    m.kind = Marker::done;
  } else if (text->rfind("cancelled", 0) == 0) {
    m.kind = Marker::cancelled;
  } else if (text->rfind("deleted", 0) == 0) {
    m.kind = Marker::deleted;
  } else {
    m.kind = Marker::failed;
    m.reason = *text;
    if (m.reason.rfind("failed: ", 0) == 0) m.reason = m.reason.substr(8);
    while (!m.reason.empty() && (m.reason.back() == '\n' || m.reason.back() == '\r')) {
      m.reason.pop_back();
    }
  }
  return m;
}

// A finished batch's bytes: its marker's count, the marker and the archive (the folder is
// walked only for a marker without a count).
std::uint64_t finished_bytes(const fs::path& dir, const StateMarker& marker) {
  if (!marker.bytes) return folder_bytes(dir);
  return *marker.bytes + marker.own_bytes + file_bytes(dir / "archive.tar");
}

// What a marker counts: the folder's files but the marker and the archive.
std::uint64_t content_bytes(const fs::path& dir) {
  const std::uint64_t all = folder_bytes(dir);
  const std::uint64_t skip = file_bytes(dir / "state") + file_bytes(dir / "archive.tar");
  return all - std::min(all, skip);
}

bool has_suffix(const std::string& name, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return name.size() > n && name.compare(name.size() - n, n, suffix) == 0;
}

// ---- ids and names -------------------------------------------------------------------------

std::string new_id() {
  std::random_device rd;
  static const char* const kHex = "0123456789abcdef";
  std::string id = "b-";
  for (int i = 0; i < 4; ++i) {
    std::uint32_t v = rd();
    for (int k = 0; k < 8; ++k) {
      id += kHex[v & 0xFu];
      v >>= 4;
    }
  }
  return id;
}

// Ids reach the file system as folder names: only [0-9a-z-], bounded, starting with "b-".
bool valid_id(const std::string& id) {
  if (id.size() < 3 || id.size() > kMaxIdLength || id.compare(0, 2, "b-") != 0) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || c == '-';
  });
}

// A scene file key becomes a path under scene/: relative, '/' separated, no "." or ".."
// components, no empty components, backslashes or control characters.
bool safe_key(const std::string& key) {
  if (key.empty() || key.size() > 1024 || key.front() == '/') return false;
  for (char c : key) {
    if (c == '\\' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return false;
  }
  std::size_t start = 0;
  for (;;) {
    const std::size_t slash = key.find('/', start);
    const std::string part =
        key.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (part.empty() || part == "." || part == "..") return false;
    if (slash == std::string::npos) return true;
    start = slash + 1;
  }
}

std::string frame_name(std::size_t n, api::ImageFormat format) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06zu.%s", n, api::to_string(format));
  return buf;
}

std::string frame_json_name(std::size_t n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06zu.json", n);
  return buf;
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// ---- spec.json: our own serialization of RenderRequest -------------------------------------

ojson vec_json(const glm::dvec3& v) { return ojson::array({v.x, v.y, v.z}); }
ojson vec_json(const glm::dvec4& v) { return ojson::array({v.x, v.y, v.z, v.w}); }

template <class J>
glm::dvec3 vec3_from(const J& j) {
  if (!j.is_array() || j.size() != 3) throw std::runtime_error("expected 3 numbers");
  return {j.at(0).template get<double>(), j.at(1).template get<double>(),
          j.at(2).template get<double>()};
}

template <class J>
glm::dvec4 vec4_from(const J& j) {
  if (!j.is_array() || j.size() != 4) throw std::runtime_error("expected 4 numbers");
  return {j.at(0).template get<double>(), j.at(1).template get<double>(),
          j.at(2).template get<double>(), j.at(3).template get<double>()};
}

ojson request_to_json(const api::RenderRequest& r) {
  ojson observer = ojson::object();
  if (r.observer.position) observer["position"] = vec_json(*r.observer.position);
  if (r.observer.orientation) observer["orientation"] = vec_json(*r.observer.orientation);
  if (r.observer.look_at) observer["look_at"] = vec_json(*r.observer.look_at);
  if (r.observer.up) observer["up"] = vec_json(*r.observer.up);
  observer["velocity"] = vec_json(r.observer.velocity);
  ojson image = {{"width", r.image.width},
                 {"height", r.image.height},
                 {"format", api::to_string(r.image.format)}};
  if (r.image.fov_y) image["fov_y"] = *r.image.fov_y;
  image["projection"] = physics::to_string(r.image.projection);
  image["exposure"] = r.image.exposure;
  image["tonemap"] = pipeline::to_string(r.image.tonemap);
  image["doppler_channel"] = r.image.doppler_channel;
  image["png_level"] = r.image.png_level;
  image["exr_compression"] = r.image.exr_compression;
  ojson render = {{"method", pipeline::to_string(r.render.method)},
                  {"face_size", r.render.face_size},
                  {"tessellation", r.render.tessellation},
                  {"doppler", r.render.effects.doppler},
                  {"searchlight", r.render.effects.searchlight},
                  {"illuminant_k", r.render.illuminant_k},
                  {"polygon_subdivision", r.render.polygon_subdivision}};
  using Kind = pipeline::Background::Kind;
  const api::BackgroundRequest& bg = r.background;
  ojson background = ojson::object();
  switch (bg.kind) {
    case Kind::color: background["color"] = vec_json(bg.color); break;
    // The image's bytes are stored once per batch (kEnvironmentFile).
    case Kind::environment: background["environment"] = kEnvironmentFile; break;
    case Kind::stars:
      background["stars"] = {
          {"count", bg.star_count}, {"seed", bg.star_seed}, {"brightness", bg.star_brightness}};
      break;
    case Kind::scene: break;
  }
  return {{"observer", observer}, {"image", image}, {"render", render}, {"background", background}};
}

// Throws (nlohmann or std::runtime_error) on a malformed spec; the caller catches.
template <class J>
api::RenderRequest request_from_json(const J& j) {
  api::RenderRequest r;
  const J& o = j.at("observer");
  if (o.contains("position")) r.observer.position = vec3_from(o.at("position"));
  if (o.contains("orientation")) r.observer.orientation = vec4_from(o.at("orientation"));
  if (o.contains("look_at")) r.observer.look_at = vec3_from(o.at("look_at"));
  if (o.contains("up")) r.observer.up = vec3_from(o.at("up"));
  r.observer.velocity = vec3_from(o.at("velocity"));
  const J& im = j.at("image");
  r.image.width = im.at("width").template get<int>();
  r.image.height = im.at("height").template get<int>();
  if (im.contains("fov_y")) r.image.fov_y = im.at("fov_y").template get<double>();
  auto format = api::parse_format(im.at("format").template get<std::string>());
  if (!format) throw std::runtime_error(format.error().message);
  r.image.format = *format;
  const J& rd = j.at("render");
  auto method = pipeline::parse_method(rd.at("method").template get<std::string>());
  if (!method) throw std::runtime_error(method.error().message);
  r.render.method = *method;
  r.render.face_size = rd.at("face_size").template get<int>();
  r.render.tessellation = rd.at("tessellation").template get<int>();
  // Members added with issue 5; batches stored before them lack them (the defaults).
  if (im.contains("projection")) {
    auto p = physics::parse_projection(im.at("projection").template get<std::string>());
    if (!p) throw std::runtime_error(p.error().message);
    r.image.projection = *p;
  }
  if (im.contains("exposure")) r.image.exposure = im.at("exposure").template get<double>();
  if (im.contains("tonemap")) {
    const std::string name = im.at("tonemap").template get<std::string>();
    auto t = pipeline::parse_tonemap(name);
    if (!t) throw std::runtime_error(t.error().message);
    r.image.tonemap = *t;
  }
  if (im.contains("doppler_channel")) {
    r.image.doppler_channel = im.at("doppler_channel").template get<bool>();
  }
  if (im.contains("png_level")) r.image.png_level = im.at("png_level").template get<int>();
  if (im.contains("exr_compression")) {
    r.image.exr_compression = im.at("exr_compression").template get<std::string>();
  }
  if (rd.contains("doppler")) r.render.effects.doppler = rd.at("doppler").template get<bool>();
  if (rd.contains("searchlight")) {
    r.render.effects.searchlight = rd.at("searchlight").template get<bool>();
  }
  if (rd.contains("polygon_subdivision")) {
    r.render.polygon_subdivision = rd.at("polygon_subdivision").template get<int>();
  }
  if (rd.contains("illuminant_k")) {
    r.render.illuminant_k = rd.at("illuminant_k").template get<double>();
  }
  if (j.contains("background")) {
    using Kind = pipeline::Background::Kind;
    const J& bg = j.at("background");
    if (bg.contains("color")) {
      r.background.kind = Kind::color;
      r.background.color = vec3_from(bg.at("color"));
    } else if (bg.contains("environment")) {
      r.background.kind = Kind::environment;
      r.background.environment_file = bg.at("environment").template get<std::string>();
      if (r.background.environment_file != kEnvironmentFile) {
        throw std::runtime_error("unknown environment file in spec");
      }
    } else if (bg.contains("stars")) {
      const J& st = bg.at("stars");
      r.background.kind = Kind::stars;
      r.background.star_count = st.at("count").template get<int>();
      r.background.star_seed = st.at("seed").template get<std::uint64_t>();
      r.background.star_brightness = st.at("brightness").template get<double>();
    }
  }
  return r;
}

// JSON has no NaN or infinity: a request that carries one cannot be persisted.
std::optional<std::string> non_finite_field(const api::RenderRequest& r) {
  auto bad3 = [](const glm::dvec3& v) {
    return !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z);
  };
  if (r.observer.position && bad3(*r.observer.position)) return "observer.position";
  if (r.observer.orientation) {
    const glm::dvec4& q = *r.observer.orientation;
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w)) {
      return "observer.orientation";
    }
  }
  if (r.observer.look_at && bad3(*r.observer.look_at)) return "observer.look_at";
  if (r.observer.up && bad3(*r.observer.up)) return "observer.up";
  if (bad3(r.observer.velocity)) return "observer.velocity";
  if (r.image.fov_y && !std::isfinite(*r.image.fov_y)) return "image.fov_y";
  return std::nullopt;
}

// ---- timings -------------------------------------------------------------------------------

ojson timings_to_json(const pipeline::StageTimings& t) {
  return ojson::parse(api::timings_json(t));
}

void add(pipeline::StageTimings& sum, const pipeline::StageTimings& t) {
  sum.faces_render += t.faces_render;
  sum.faces_transfer += t.faces_transfer;
  sum.sphere += t.sphere;
  sum.readback += t.readback;
  sum.encode += t.encode;
  sum.total += t.total;
}

// ---- ustar ---------------------------------------------------------------------------------

// A minimal POSIX ustar writer: 512-byte headers with octal fields and a checksum, file data
// padded to 512 bytes, two zero blocks at the end. Names up to 100 bytes (ours are short).
class TarWriter {
 public:
  explicit TarWriter(fs::path path) : path_(std::move(path)) {}
  ~TarWriter() {
    if (fd_ >= 0) ::close(fd_);
  }
  TarWriter(const TarWriter&) = delete;
  TarWriter& operator=(const TarWriter&) = delete;

  Status open() {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) return io_error("cannot create", path_, errno);
    return {};
  }

  Status add(const std::string& name, const std::uint8_t* data, std::size_t size,
             std::int64_t mtime) {
    if (name.empty() || name.size() > 100) {
      return make_error(ErrorCode::internal, "tar member name too long: " + name);
    }
    if (size > 077777777777ULL) {
      return make_error(ErrorCode::limit_exceeded, "tar member over 8 GiB: " + name);
    }
    std::array<char, 512> h{};
    std::memcpy(h.data(), name.data(), name.size());
    octal(h.data() + 100, 8, 0644);   // mode
    octal(h.data() + 108, 8, 0);      // uid
    octal(h.data() + 116, 8, 0);      // gid
    octal(h.data() + 124, 12, size);  // size
    octal(h.data() + 136, 12, static_cast<std::uint64_t>(std::max<std::int64_t>(mtime, 0)));
    h[156] = '0';                             // regular file
    std::memcpy(h.data() + 257, "ustar", 6);  // magic + NUL
    h[263] = '0';                             // version "00"
    h[264] = '0';
    std::memset(h.data() + 148, ' ', 8);  // checksum
    unsigned sum = 0;
    for (char c : h) sum += static_cast<unsigned char>(c);
    std::snprintf(h.data() + 148, 8, "%06o", sum);  // 6 digits, NUL; byte 155 stays ' '
    h[155] = ' ';
    if (auto st = put(h.data(), h.size()); !st) return st;
    if (auto st = put(data, size); !st) return st;
    static const std::array<char, 512> kZero{};
    const std::size_t pad = (512 - size % 512) % 512;
    return put(kZero.data(), pad);
  }

  std::uint64_t written() const { return written_; }

  // The bytes a member of `size` bytes takes in the archive, and the end-of-archive blocks.
  static std::uint64_t member_bytes(std::uint64_t size) { return 512 + (size + 511) / 512 * 512; }
  static constexpr std::uint64_t kEndBytes = 1024;

  Status finish() {
    static const std::array<char, 1024> kZero{};
    if (auto st = put(kZero.data(), kZero.size()); !st) return st;
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) return io_error("cannot write", path_, errno);
    return {};
  }

 private:
  // `width` bytes: width-1 zero-padded octal digits and a NUL.
  static void octal(char* field, std::size_t width, std::uint64_t value) {
    for (std::size_t i = width - 1; i-- > 0;) {
      field[i] = static_cast<char>('0' + (value & 7u));
      value >>= 3;
    }
    field[width - 1] = '\0';
  }

  Status put(const void* data, std::size_t size) {
    const auto* p = static_cast<const char*>(data);
    while (size > 0) {
      const ssize_t n = ::write(fd_, p, size);
      if (n < 0) {
        if (errno == EINTR) continue;
        return io_error("cannot write", path_, errno);
      }
      p += n;
      size -= static_cast<std::size_t>(n);
      written_ += static_cast<std::uint64_t>(n);
    }
    return {};
  }

  fs::path path_;
  int fd_ = -1;
  std::uint64_t written_ = 0;
};

}  // namespace

// ---- the manager ---------------------------------------------------------------------------

namespace {

struct FrameRecord {
  bool done = false;
  pipeline::StageTimings timings;
  double queue_ms = 0.0;
};

// One batch in memory. Everything but archive_mu and the immutable fields (id, dir,
// created_at_ns, formats, requests, scene_*) is guarded by Impl::mu.
struct Batch {
  std::string id;
  fs::path dir;
  std::int64_t created_at_ns = 0;
  std::vector<api::ImageFormat> formats;     // per frame
  std::vector<api::RenderRequest> requests;  // per frame; empty once the batch is finished
  bool scene_builtin = true;
  std::string scene_main_file;
  std::vector<std::string> scene_files;  // keys under scene/

  std::vector<FrameRecord> frames;
  std::size_t frames_done = 0;
  pipeline::StageTimings totals;
  bool cancelled = false;
  bool failed = false;
  bool running = false;
  bool removed = false;     // deleted while the runner held it: the runner removes the folder
  std::uint64_t bytes = 0;  // what its marker counts (see content_bytes); kept while unfinished
  std::string error;

  std::mutex archive_mu;  // one archive build at a time
  std::mutex state_mu;    // one state marker write at a time (they share "state.tmp")
  std::size_t archive_frames = static_cast<std::size_t>(-1);  // frames_done at the last build

  bool finished() const { return cancelled || failed || frames_done == frames.size(); }
};

// Builds a Batch from its spec.json (throws on a malformed spec).
template <class J>
std::shared_ptr<Batch> batch_from_spec(const std::string& id, const fs::path& dir, const J& spec) {
  auto b = std::make_shared<Batch>();
  b->id = id;
  b->dir = dir;
  if (spec.at("version").template get<int>() != kSpecVersion) {
    throw std::runtime_error("unknown spec version " + spec.at("version").dump());
  }
  if (spec.at("id").template get<std::string>() != id)
    throw std::runtime_error("spec names another id");
  b->created_at_ns = spec.at("created_at_ns").template get<std::int64_t>();
  const J& scene = spec.at("scene");
  const std::string kind = scene.at("kind").template get<std::string>();
  if (kind == "files") {
    b->scene_builtin = false;
    b->scene_main_file = scene.at("main_file").template get<std::string>();
    for (const auto& f : scene.at("files")) {
      std::string key = f.template get<std::string>();
      if (!safe_key(key)) throw std::runtime_error("unsafe scene file name in spec");
      b->scene_files.push_back(std::move(key));
    }
  } else if (kind != "builtin") {
    throw std::runtime_error("unknown scene kind '" + kind + "'");
  }
  const J& frames = spec.at("frames");
  if (!frames.is_array() || frames.empty()) throw std::runtime_error("no frames");
  if (frames.size() != spec.at("frames_total").template get<std::size_t>()) {
    throw std::runtime_error("frames_total does not match the frames");
  }
  std::shared_ptr<const std::vector<std::uint8_t>> environment;
  for (const auto& f : frames) {
    b->requests.push_back(request_from_json(f));
    b->formats.push_back(b->requests.back().image.format);
    api::BackgroundRequest& bg = b->requests.back().background;
    if (bg.kind == pipeline::Background::Kind::environment) {
      if (!environment) {
        auto text = read_text(dir / kEnvironmentFile);
        if (!text) throw std::runtime_error(text.error().message);
        environment = std::make_shared<const std::vector<std::uint8_t>>(text->begin(), text->end());
      }
      bg.environment = environment;
    }
  }
  b->frames.resize(b->requests.size());
  return b;
}

}  // namespace

struct BatchManager::Impl {
  Impl(std::string dir, FrameRenderer& r, SceneSource& s, BatchLimits l)
      : data_dir(std::move(dir)),
        batches_dir(data_dir / "batches"),
        renderer(r),
        scenes(s),
        limits(l) {}

  fs::path data_dir;
  fs::path batches_dir;
  FrameRenderer& renderer;
  SceneSource& scenes;
  BatchLimits limits;

  std::mutex lifecycle_mu;  // start() / stop()
  std::thread runner;

  mutable std::mutex mu;
  std::condition_variable cv;                             // queue changes, stop, cancel
  std::map<std::string, std::shared_ptr<Batch>> batches;  // loaded so far
  std::deque<std::shared_ptr<Batch>> queue;               // unfinished, in creation order
  // Every finished batch on disk, loaded or not, and when it finished (ns since the epoch,
  // from its state marker's mtime): what the expiry pass walks without loading anything.
  std::map<std::string, std::int64_t> finished_at;
  // Deleted while the runner held them: not_found already, removed when the runner lets go.
  std::set<std::string> removing;
  std::size_t reserved = 0;          // create() calls past the limit check, not yet queued
  std::uint64_t used_bytes = 0;      // files under batches/: counted at start, then tracked
  std::uint64_t reserved_bytes = 0;  // being written by create() and archive()
  bool started = false;  // start() has listed the folder (lazily found unfinished ones queue)
  bool stopping = false;
  std::chrono::steady_clock::time_point next_expiry{};  // the runner's next expiry pass

  // ---- loading ----

  // Reads a batch folder: spec, state marker, finished frames and their timings.
  Result<std::shared_ptr<Batch>> load(const std::string& id, bool clean_temporaries) {
    const fs::path dir = batches_dir / id;
    const StateMarker marker = read_marker(dir);
    if (marker.kind == Marker::deleted) {
      return make_error(ErrorCode::not_found, "batch " + id + " is being removed");
    }
    auto spec_text = read_text(dir / "spec.json");
    if (!spec_text) return spec_text.error();
    std::shared_ptr<Batch> b;
    try {
      b = batch_from_spec(id, dir, json::parse(*spec_text));
    } catch (const std::exception& e) {
      return make_error(ErrorCode::io, "batch " + id + ": unreadable spec.json: " + e.what());
    }
    if (marker.kind == Marker::cancelled) b->cancelled = true;
    if (marker.kind == Marker::failed) {
      b->failed = true;
      b->error = marker.reason;
    }
    std::set<std::string> present;
    std::error_code ec;
    for (fs::directory_iterator it(dir / "frames", ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (has_suffix(name, ".tmp")) {
        if (clean_temporaries) fs::remove(it->path(), ec);
        ec.clear();
        continue;
      }
      present.insert(name);
    }
    for (std::size_t n = 0; n < b->frames.size(); ++n) {
      if (!present.count(frame_name(n, b->formats[n]))) continue;
      FrameRecord& f = b->frames[n];
      f.done = true;
      ++b->frames_done;
      if (auto text = read_text(dir / "frames" / frame_json_name(n))) {
        try {
          const json j = json::parse(*text);
          f.timings = api::timings_from_json(j.at("timings"));
          f.queue_ms = j.value("queue_ms", 0.0);
        } catch (const std::exception&) {
          // Timings are informative; a damaged file leaves them at zero.
        }
      }
      add(b->totals, f.timings);
    }
    if (b->finished()) {
      b->requests.clear();
    } else {
      b->bytes = content_bytes(dir);
    }
    return b;
  }

  // True when the finished batch `id` is past its TTL (mu held). The runner removes it on its
  // next expiry pass; until then it already answers not_found.
  bool expired_locked(const std::string& id, std::int64_t now) const {
    if (limits.ttl_s <= 0) return false;
    auto it = finished_at.find(id);
    return it != finished_at.end() && now - it->second >= limits.ttl_s * 1000000000LL;
  }

  void sort_queue_locked() {
    std::stable_sort(queue.begin(), queue.end(), [](const auto& a, const auto& b) {
      return a->created_at_ns != b->created_at_ns ? a->created_at_ns < b->created_at_ns
                                                  : a->id < b->id;
    });
  }

  // The batch with this id: from memory, else from disk (finished batches are loaded here, on
  // first access, not at start). Ids are checked before they touch the file system.
  Result<std::shared_ptr<Batch>> find(const std::string& id) {
    if (!valid_id(id)) return make_error(ErrorCode::not_found, "no such batch", "id");
    auto gone = [&] { return make_error(ErrorCode::not_found, "no batch '" + id + "'", "id"); };
    {
      std::lock_guard lk(mu);
      if (removing.count(id) || expired_locked(id, now_ns())) return gone();
      if (auto it = batches.find(id); it != batches.end()) return it->second;
    }
    std::error_code ec;
    if (!fs::is_directory(batches_dir / id, ec)) return gone();
    auto loaded = load(id, false);
    if (!loaded) {
      if (loaded.error().code == ErrorCode::not_found) return gone();
      return loaded.error();
    }
    std::lock_guard lk(mu);
    // A removal renames the folder under mu: one that ran while this loaded wins.
    if (removing.count(id) || !fs::is_directory(batches_dir / id, ec)) return gone();
    auto [it, inserted] = batches.emplace(id, *loaded);
    const std::shared_ptr<Batch>& b = it->second;
    if (inserted && started && !b->finished()) {
      // Marked done, but a frame is missing (lost by the disk): render it again.
      finished_at.erase(id);
      queue.push_back(b);
      sort_queue_locked();
      cv.notify_all();
    }
    return b;
  }

  // ---- start-up ----

  struct Scan {
    std::vector<std::shared_ptr<Batch>> loaded;       // unfinished ones among them are queued
    std::map<std::string, std::int64_t> finished_at;  // finished batches, not loaded
    std::uint64_t bytes = 0;
  };

  // Lists the batch folders. A finished batch costs a stat and a read of its state marker (no
  // spec is parsed); an unfinished one is loaded, to be resumed. Finishes what a crash left:
  // a create() or a removal that did not complete.
  Status scan(Scan& out) {
    std::error_code ec;
    for (fs::directory_iterator it(batches_dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      std::error_code ignored;
      if ((has_suffix(name, ".tmp") || has_suffix(name, ".del")) &&
          valid_id(name.substr(0, name.size() - 4))) {
        fs::remove_all(it->path(), ignored);
        continue;
      }
      if (!valid_id(name) || !it->is_directory(ignored)) continue;
      scan_one(name, it->path(), out);
    }
    if (ec) {
      return make_error(ErrorCode::io,
                        "cannot list '" + batches_dir.string() + "': " + ec.message());
    }
    return {};
  }

  void scan_one(const std::string& id, const fs::path& dir, Scan& out) {
    const StateMarker marker = read_marker(dir);
    if (marker.kind == Marker::deleted) {  // deleted while it ran, then the server stopped
      std::error_code ignored;
      fs::remove_all(dir, ignored);
      return;
    }
    if (marker.kind != Marker::none) {
      out.finished_at.emplace(id, marker.mtime_ns);
      out.bytes += finished_bytes(dir, marker);
      return;
    }
    std::shared_ptr<Batch> b;
    {
      std::lock_guard lk(mu);
      if (auto known = batches.find(id); known != batches.end()) b = known->second;
    }
    if (!b) {
      auto loaded = load(id, true);
      if (!loaded) {
        std::cerr << "terrell: skipping batch " << id << ": " << loaded.error().message << "\n";
        out.bytes += folder_bytes(dir);
        return;
      }
      b = *loaded;
    }
    if (b->finished()) {
      // Done without a marker (stored by an older version, or a crash just before the marker):
      // write it now so the next start skips this batch; its TTL counts from now.
      const std::string text = marker_text("done", content_bytes(dir));
      if (auto st = write_file_atomic(dir / "state", text, true); !st) {
        std::cerr << "terrell: batch " << id << ": " << st.error().message << "\n";
      }
      out.finished_at.emplace(id, now_ns());
    }
    out.loaded.push_back(b);
    out.bytes += folder_bytes(dir);
  }

  // ---- the quota ----

  bool over_quota_locked(std::uint64_t need) const {
    return limits.max_disk_bytes > 0 && used_bytes + reserved_bytes + need > limits.max_disk_bytes;
  }

  std::string quota_text_locked() const {
    return std::to_string(used_bytes + reserved_bytes) + " of " +
           std::to_string(limits.max_disk_bytes) + " bytes used";
  }

  // The file system keeps min_free_bytes free after `need` more bytes. When it cannot be asked
  // (the folder does not exist yet), the writes themselves report a full disk.
  Status check_free_space(std::uint64_t need) const {
    if (limits.min_free_bytes == 0) return {};
    struct statvfs v {};
    if (::statvfs(batches_dir.c_str(), &v) != 0 && ::statvfs(data_dir.c_str(), &v) != 0) return {};
    const std::uint64_t free = static_cast<std::uint64_t>(v.f_bavail) * v.f_frsize;
    if (free >= limits.min_free_bytes && free - limits.min_free_bytes >= need) return {};
    return make_error(ErrorCode::insufficient_storage,
                      "the data folder's file system has " + std::to_string(free) +
                          " bytes free; batches keep " + std::to_string(limits.min_free_bytes) +
                          " free and this one needs " + std::to_string(need));
  }

  // ---- removal ----

  // Renames the batch folder to "<id>.del" (mu held, so find() never sees it half gone); an
  // empty path when it is already gone.
  Result<fs::path> move_away_locked(const std::string& id) {
    const fs::path dir = batches_dir / id;
    const fs::path del = batches_dir / (id + ".del");
    std::error_code ec;
    if (fs::exists(del, ec)) fs::remove_all(del, ec);  // a removal that did not finish
    if (::rename(dir.c_str(), del.c_str()) != 0) {
      const int e = errno;
      if (e == ENOENT) return fs::path();
      return io_error("cannot remove batch " + id, dir, e);
    }
    return del;
  }

  // Takes a batch the runner does not hold out of the manager (mu held); the caller deletes
  // the returned folder with discard(), outside the lock.
  Result<fs::path> detach_locked(const std::string& id) {
    if (auto it = batches.find(id); it != batches.end()) {
      it->second->removed = true;
      queue.erase(std::remove(queue.begin(), queue.end(), it->second), queue.end());
      batches.erase(it);
    }
    finished_at.erase(id);
    return move_away_locked(id);
  }

  // Deletes a folder that move_away_locked() renamed and gives its bytes back to the quota.
  void discard(const fs::path& dir) {
    if (dir.empty()) return;
    const std::uint64_t bytes = folder_bytes(dir);
    std::error_code ec;
    // A write that was under way when the folder was renamed (an archive being built for a
    // reader) can still add a file while it is deleted: try again, briefly.
    for (int attempt = 0; attempt < 10; ++attempt) {
      ec.clear();
      fs::remove_all(dir, ec);
      std::error_code ignored;
      if (!ec || !fs::exists(dir, ignored)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::uint64_t left = 0;
    if (ec) {
      left = folder_bytes(dir);  // start() tries again
      std::cerr << "terrell: cannot remove '" << dir.string() << "': " << ec.message() << "\n";
    }
    std::lock_guard lk(mu);
    used_bytes -= std::min(used_bytes, bytes - std::min(bytes, left));
  }

  // The expiry pass, at most once per interval: removes finished batches past their TTL. The
  // runner calls it between batches, between frames and on a timer in its wait, so it needs
  // no thread of its own; the first pass runs right after start().
  void expire_due() {
    if (limits.ttl_s <= 0) return;
    std::vector<fs::path> doomed;
    {
      std::lock_guard lk(mu);
      const auto now = std::chrono::steady_clock::now();
      if (now < next_expiry) return;
      next_expiry = now + expiry_interval();
      const std::int64_t wall = now_ns();
      std::vector<std::string> ids;
      for (const auto& entry : finished_at) {
        if (!expired_locked(entry.first, wall)) continue;
        auto it = batches.find(entry.first);
        if (it != batches.end() && it->second->running) continue;  // the runner still holds it
        ids.push_back(entry.first);
      }
      for (const std::string& id : ids) {
        auto moved = detach_locked(id);
        if (moved) doomed.push_back(*moved);  // else logged; it stays until the next start
      }
    }
    for (const fs::path& dir : doomed) discard(dir);
  }

  // A quarter of the TTL, within [50 ms, 1 min]: find() already answers not_found for an
  // expired batch, so the interval only bounds how long its bytes stay on disk.
  std::chrono::milliseconds expiry_interval() const {
    const std::int64_t quarter_ms = std::min<std::int64_t>(limits.ttl_s, 240) * 250;
    return std::chrono::milliseconds(std::max<std::int64_t>(quarter_ms, 50));
  }

  // ---- state changes ----

  // Writes the state marker and counts its bytes.
  Status write_state(Batch& b, const std::string& text, bool sync) {
    std::lock_guard state_lock(b.state_mu);
    const fs::path path = b.dir / "state";
    const std::uint64_t old = file_bytes(path);
    if (auto st = write_file_atomic(path, text, sync); !st) return st;
    std::lock_guard lk(mu);
    used_bytes = used_bytes - std::min(used_bytes, old) + text.size();
    return {};
  }

  void mark_done(Batch& b) {
    // The frames' renames are made durable before the marker says they are all there.
    sync_dir(b.dir / "frames");
    std::uint64_t bytes = 0;
    {
      std::lock_guard lk(mu);
      bytes = b.bytes;
    }
    if (auto st = write_state(b, marker_text("done", bytes), true); !st) {
      // Without the marker a restart loads the batch and finds it done from its frames.
      std::cerr << "terrell: batch " << b.id << ": " << st.error().message << "\n";
    }
  }

  void mark_failed(const std::shared_ptr<Batch>& b, const std::string& reason) {
    {
      std::lock_guard lk(mu);
      if (b->removed) {  // deleted meanwhile: its folder goes when the runner lets go
        b->failed = true;
        return;
      }
    }
    std::uint64_t bytes = 0;
    {
      std::lock_guard lk(mu);
      bytes = b->bytes;
    }
    // Persisting is best effort: if the disk is gone the batch fails in memory anyway.
    if (auto st = write_state(*b, marker_text("failed: " + reason, bytes), false); !st) {
      std::cerr << "terrell: batch " << b->id << ": " << st.error().message << "\n";
    }
    std::lock_guard lk(mu);
    b->failed = true;
    b->error = reason;
    if (!b->removed) finished_at[b->id] = now_ns();
  }

  // ---- the runner ----

  void run() {
    for (;;) {
      expire_due();
      std::shared_ptr<Batch> b;
      {
        std::unique_lock lk(mu);
        const auto ready = [&] { return stopping || !queue.empty(); };
        if (limits.ttl_s > 0) {
          cv.wait_until(lk, next_expiry, ready);
        } else {
          cv.wait(lk, ready);
        }
        if (stopping) return;
        if (queue.empty()) continue;  // woken by the timer: an expiry pass
        b = queue.front();
        b->running = true;
      }
      process(b);
      let_go(b);
      std::lock_guard lk(mu);
      if (stopping) return;
    }
  }

  // The runner is done with `b` for now: forgets a finished batch's requests and removes the
  // folder of a batch deleted while it ran (only now: never under the runner's feet).
  void let_go(const std::shared_ptr<Batch>& b) {
    std::string cancelled_marker;
    {
      std::lock_guard lk(mu);
      if (b->cancelled && !b->failed && !b->removed) {
        cancelled_marker = marker_text("cancelled", b->bytes);
      }
    }
    // cancel() wrote the marker before the frame in progress landed: count that frame too.
    if (!cancelled_marker.empty()) {
      if (auto st = write_state(*b, cancelled_marker, false); !st) {
        std::cerr << "terrell: batch " << b->id << ": " << st.error().message << "\n";
      }
    }
    std::optional<Result<fs::path>> moved;
    {
      std::lock_guard lk(mu);
      const bool done =
          !b->removed && !b->cancelled && !b->failed && b->frames_done == b->frames.size();
      b->running = false;
      if (b->finished()) {
        b->requests.clear();
        b->requests.shrink_to_fit();
        queue.erase(std::remove(queue.begin(), queue.end(), b), queue.end());
      }
      if (b->removed) {
        removing.erase(b->id);
        moved = move_away_locked(b->id);
      } else if (done) {
        finished_at[b->id] = now_ns();
      }
    }
    if (moved && *moved) discard(**moved);
  }

  // Waits `d` or until stop/cancel; true when the runner should give up on this batch.
  bool pause(const std::shared_ptr<Batch>& b, std::chrono::milliseconds d) {
    std::unique_lock lk(mu);
    return cv.wait_for(lk, d, [&] { return stopping || b->cancelled; });
  }

  void process(const std::shared_ptr<Batch>& b) {
    api::SceneSpec spec;
    if (!b->scene_builtin) {
      spec.kind = api::SceneSpec::Kind::files;
      spec.main_file = b->scene_main_file;
      for (const auto& key : b->scene_files) {
        auto bytes = read_file(b->dir / "scene" / key);
        if (!bytes) return mark_failed(b, "scene file '" + key + "': " + bytes.error().message);
        spec.files[key] = std::move(*bytes);
      }
    }
    std::string key;
    auto scene = scenes.load(spec, &key);
    spec.files.clear();
    if (!scene) return mark_failed(b, "scene: " + scene.error().message);
    if (!*scene) return mark_failed(b, "scene: not loaded");

    for (std::size_t n = 0; n < b->requests.size(); ++n) {
      expire_due();
      {
        std::lock_guard lk(mu);
        if (stopping || b->cancelled) return;
        if (b->frames[n].done) continue;
      }
      RenderTask task;
      task.scene = *scene;
      task.scene_key = key;
      task.request = b->requests[n];
      std::optional<Result<RenderResult>> result;
      for (;;) {
        result.emplace(renderer.render(task));
        if (*result) break;
        const ErrorCode code = (*result).error().code;
        if (code == ErrorCode::overloaded || code == ErrorCode::deadline_exceeded) {
          if (pause(b, std::chrono::milliseconds(50))) return;
        } else if (code == ErrorCode::unavailable) {
          // No worker now (starting up or shutting down): not the batch's fault.
          if (pause(b, std::chrono::milliseconds(250))) return;
        } else {
          break;
        }
      }
      if (!*result) {
        return mark_failed(b, "frame " + std::to_string(n) + ": " + (*result).error().message);
      }
      const RenderResult& r = **result;
      if (auto st = store_frame(*b, n, r); !st) return mark_failed(b, st.error().message);
      bool last = false;
      {
        std::lock_guard lk(mu);
        last = b->frames_done + 1 == b->frames.size() && !b->cancelled && !b->removed;
      }
      // Persisted before the batch reads as done, so that done always has its marker.
      if (last) mark_done(*b);
      std::lock_guard lk(mu);
      FrameRecord& f = b->frames[n];
      f.done = true;
      f.timings = r.output.timings;
      f.queue_ms = r.queue_ms;
      ++b->frames_done;
      add(b->totals, f.timings);
    }
  }

  // Writes frame n if it fits the quota: timings first, then the image (a present image always
  // has its timings). Errors name the batch and frame, not the files' paths.
  Status store_frame(Batch& b, std::size_t n, const RenderResult& r) {
    const std::string where = "batch " + b.id + ", frame " + std::to_string(n) + ": ";
    ojson j = {{"frame", n},
               {"queue_ms", r.queue_ms},
               {"face_size", r.output.face_size},
               {"tessellation", r.output.tessellation},
               {"timings", timings_to_json(r.output.timings)}};
    const std::string text = j.dump();
    const std::uint64_t need = text.size() + r.output.bytes.size();
    {
      std::lock_guard lk(mu);
      if (over_quota_locked(need)) {
        return make_error(ErrorCode::insufficient_storage,
                          where + "cannot write: the batch folders are over their quota (" +
                              quota_text_locked() + ", the frame needs " + std::to_string(need) +
                              ")");
      }
      used_bytes += need;
      b.bytes += need;
    }
    const fs::path frames = b.dir / "frames";
    std::uint64_t unwritten = need;
    Status st = write_file_atomic(frames / frame_json_name(n), text, false);
    if (st) {
      unwritten = r.output.bytes.size();
      st = write_file_atomic(frames / frame_name(n, b.formats[n]), r.output.bytes.data(),
                             r.output.bytes.size(), true);
      if (st) unwritten = 0;
    }
    if (unwritten > 0) {
      std::lock_guard lk(mu);
      used_bytes -= std::min(used_bytes, unwritten);
      b.bytes -= std::min(b.bytes, unwritten);
    }
    if (!st) return make_error(st.error().code, where + st.error().message);
    return {};
  }

  // ---- create ----

  // What the runner needs, in our own format (no api JSON parser).
  static ojson make_spec(const std::string& id, const api::BatchBody& body,
                         const api::SceneSpec& scene) {
    ojson scene_json = {{"kind", "builtin"}};
    if (scene.kind == api::SceneSpec::Kind::files) {
      ojson files = ojson::array();
      for (const auto& entry : scene.files) files.push_back(entry.first);
      scene_json = {{"kind", "files"}, {"main_file", scene.main_file}, {"files", files}};
      if (body.scene.kind == api::SceneSpec::Kind::id) scene_json["source_id"] = body.scene.id;
    }
    ojson frames = ojson::array();
    for (const auto& r : body.frames) frames.push_back(request_to_json(r));
    return {{"version", kSpecVersion},   {"id", id},
            {"created_at_ns", now_ns()}, {"frames_total", body.frames.size()},
            {"scene", scene_json},       {"frames", frames}};
  }

  // Every frame of a batch shares the one environment background, stored once.
  static const std::vector<std::uint8_t>* environment_of(const api::BatchBody& body) {
    for (const api::RenderRequest& r : body.frames) {
      if (r.background.kind == pipeline::Background::Kind::environment &&
          r.background.environment) {
        return r.background.environment.get();
      }
    }
    return nullptr;
  }

  // The bytes persist() writes: known before anything is written, for the quota.
  static std::uint64_t bytes_to_store(const api::BatchBody& body, const api::SceneSpec& scene,
                                      const std::string& spec_text) {
    std::uint64_t total = body.source_json.size() + spec_text.size();
    if (const auto* env = environment_of(body)) total += env->size();
    if (scene.kind == api::SceneSpec::Kind::files) {
      for (const auto& entry : scene.files) total += entry.second.size();
    }
    return total;
  }

  // Writes the batch folder under "<id>.tmp" and renames it.
  Status persist(const std::string& id, const api::BatchBody& body, const api::SceneSpec& scene,
                 const std::string& spec_text) {
    std::error_code ec;
    fs::create_directories(batches_dir, ec);
    if (ec) return make_error(ErrorCode::io, "cannot create the batch folder: " + ec.message());
    const fs::path tmp = batches_dir / (id + ".tmp");
    const fs::path dir = batches_dir / id;
    auto fail = [&](Error e) {
      std::error_code ignored;
      fs::remove_all(tmp, ignored);
      e.message = "cannot store the batch: " + e.message;
      return e;
    };
    for (const fs::path& d : {tmp, tmp / "scene", tmp / "frames"}) {
      if (!fs::create_directory(d, ec)) {
        return fail(make_error(ErrorCode::io,
                               "cannot create a folder: " + (ec ? ec.message() : "it exists")));
      }
    }
    if (auto st = write_file(tmp / "request.json", body.source_json, true); !st) {
      return fail(st.error());
    }
    if (const auto* env = environment_of(body)) {
      if (auto st = write_file(tmp / kEnvironmentFile, env->data(), env->size(), true); !st) {
        return fail(st.error());
      }
    }
    if (scene.kind == api::SceneSpec::Kind::files) {
      for (const auto& [key, bytes] : scene.files) {
        const fs::path p = tmp / "scene" / key;
        if (key.find('/') != std::string::npos) {
          fs::create_directories(p.parent_path(), ec);
          if (ec) return fail(make_error(ErrorCode::io, "cannot create a folder: " + ec.message()));
        }
        if (auto st = write_file(p, bytes.data(), bytes.size(), true); !st) return fail(st.error());
      }
    }
    if (auto st = write_file(tmp / "spec.json", spec_text, true); !st) return fail(st.error());
    fs::rename(tmp, dir, ec);
    if (ec) return fail(make_error(ErrorCode::io, "cannot rename its folder: " + ec.message()));
    return {};
  }

  // ---- delete ----

  // DELETE of a batch that is (or may be) unfinished: cancelled and removed, now if the runner
  // does not hold it, else when the runner lets go of it.
  Status remove_loaded(const std::string& id) {
    auto found = find(id);
    if (!found) return found.error();
    const std::shared_ptr<Batch> b = *found;
    std::optional<Result<fs::path>> moved;
    {
      std::lock_guard lk(mu);
      if (b->finished() && !b->running) moved = detach_locked(id);
    }
    if (!moved) {
      // Persisted first: if the server stops before the runner lets go, start() removes the
      // folder instead of resuming it.
      if (auto st = write_state(*b, "deleted\n", false); !st) {
        return make_error(ErrorCode::io, "cannot delete batch '" + id + "': " + st.error().message);
      }
      std::lock_guard lk(mu);
      b->cancelled = true;
      if (b->running) {
        b->removed = true;
        batches.erase(id);
        finished_at.erase(id);
        removing.insert(id);
      } else {
        moved = detach_locked(id);
      }
    }
    cv.notify_all();
    if (!moved) return {};
    if (!*moved) return moved->error();
    discard(**moved);
    return {};
  }
};

// ---- public interface ------------------------------------------------------------------

BatchManager::BatchManager(std::string data_dir, FrameRenderer& renderer, SceneSource& scenes,
                           BatchLimits limits)
    : impl_(std::make_unique<Impl>(std::move(data_dir), renderer, scenes, limits)) {}

BatchManager::~BatchManager() { stop(); }

Status BatchManager::start() {
  Impl& m = *impl_;
  std::lock_guard life(m.lifecycle_mu);
  if (m.runner.joinable()) return {};
  std::error_code ec;
  fs::create_directories(m.batches_dir, ec);
  if (ec || !fs::is_directory(m.batches_dir, ec)) {
    return make_error(ErrorCode::io, "data folder '" + m.data_dir.string() +
                                         "' cannot be used: cannot create '" +
                                         m.batches_dir.string() + "'" +
                                         (ec ? ": " + ec.message() : std::string()));
  }
  const fs::path probe = m.batches_dir / (".probe-" + new_id());
  if (auto st = write_file(probe, "probe", false); !st) {
    ::unlink(probe.c_str());
    return make_error(ErrorCode::io, "data folder '" + m.data_dir.string() +
                                         "' is not writable: " + st.error().message);
  }
  if (::unlink(probe.c_str()) != 0) {
    return io_error("data folder is not writable: cannot remove", probe, errno);
  }

  Impl::Scan found;
  if (auto st = m.scan(found); !st) return st;

  std::lock_guard lk(m.mu);
  for (auto& b : found.loaded) {
    auto& slot = m.batches.emplace(b->id, b).first->second;
    if (!slot->finished() && std::find(m.queue.begin(), m.queue.end(), slot) == m.queue.end()) {
      m.queue.push_back(slot);
    }
  }
  for (const auto& [id, at] : found.finished_at) m.finished_at.emplace(id, at);
  // What is on disk now, batches created before start() included (their folders were listed).
  m.used_bytes = found.bytes;
  m.sort_queue_locked();
  m.started = true;
  m.next_expiry = {};  // the first expiry pass runs at once, on the runner
  m.stopping = false;
  m.runner = std::thread([&m] { m.run(); });
  return {};
}

void BatchManager::stop() {
  Impl& m = *impl_;
  std::lock_guard life(m.lifecycle_mu);
  if (!m.runner.joinable()) return;
  {
    std::lock_guard lk(m.mu);
    m.stopping = true;
  }
  m.cv.notify_all();
  m.runner.join();
}

Result<std::string> BatchManager::create(const api::BatchBody& body) {
  Impl& m = *impl_;
  if (body.frames.empty()) {
    return make_error(ErrorCode::invalid_argument, "a batch needs at least one frame", "frames");
  }
  for (std::size_t n = 0; n < body.frames.size(); ++n) {
    if (auto field = non_finite_field(body.frames[n])) {
      const std::string path = "frames[" + std::to_string(n) + "]." + *field;
      return make_error(ErrorCode::invalid_argument, path + " must be finite", path);
    }
  }
  api::SceneSpec scene = body.scene;
  if (scene.kind == api::SceneSpec::Kind::id) {
    auto files = m.scenes.files_for(scene.id);
    if (!files) return files.error();
    if (files->kind != api::SceneSpec::Kind::files) {
      return make_error(ErrorCode::internal, "stored scene '" + scene.id + "' has no files");
    }
    scene = std::move(*files);
  }
  if (scene.kind == api::SceneSpec::Kind::files) {
    if (scene.files.empty()) {
      return make_error(ErrorCode::invalid_argument, "the scene has no files", "scene");
    }
    for (const auto& entry : scene.files) {
      if (!safe_key(entry.first)) {
        return make_error(ErrorCode::invalid_argument,
                          "scene file name '" + entry.first +
                              "' must be a relative path without '.' or '..' parts",
                          "scene");
      }
    }
    if (!scene.main_file.empty() && !scene.files.count(scene.main_file)) {
      return make_error(ErrorCode::invalid_argument,
                        "scene main file '" + scene.main_file + "' is not among its files",
                        "scene");
    }
  }

  const std::string id = new_id();
  const ojson spec = Impl::make_spec(id, body, scene);
  const std::string spec_text = spec.dump();
  // Checked before anything is written: a refused batch leaves nothing behind.
  const std::uint64_t need = Impl::bytes_to_store(body, scene, spec_text);
  if (auto st = m.check_free_space(need); !st) return st.error();
  {
    std::lock_guard lk(m.mu);
    if (m.queue.size() + m.reserved >= m.limits.max_batches_queued) {
      return make_error(ErrorCode::overloaded, std::to_string(m.queue.size() + m.reserved) +
                                                   " batches are waiting (the limit is " +
                                                   std::to_string(m.limits.max_batches_queued) +
                                                   "); try again later");
    }
    if (m.over_quota_locked(need)) {
      return make_error(ErrorCode::insufficient_storage,
                        "the batch folders are over their quota (" + m.quota_text_locked() +
                            ", this batch needs " + std::to_string(need) +
                            "): delete finished batches or wait for them to expire");
    }
    ++m.reserved;
    m.reserved_bytes += need;
  }
  Status stored = m.persist(id, body, scene, spec_text);
  std::shared_ptr<Batch> b;
  if (stored) {
    try {
      b = batch_from_spec(id, m.batches_dir / id, spec);
    } catch (const std::exception& e) {
      std::error_code ignored;
      fs::remove_all(m.batches_dir / id, ignored);
      stored = make_error(ErrorCode::internal,
                          std::string("batch spec does not round-trip: ") + e.what());
    }
  }
  std::lock_guard lk(m.mu);
  --m.reserved;
  m.reserved_bytes -= need;
  if (!stored) return stored.error();
  m.used_bytes += need;
  b->bytes = need;
  auto& slot = m.batches.emplace(id, b).first->second;
  m.queue.push_back(slot);
  m.cv.notify_all();
  return id;
}

Result<BatchStatus> BatchManager::status(const std::string& id) const {
  auto b = impl_->find(id);
  if (!b) return b.error();
  std::lock_guard lk(impl_->mu);
  const Batch& batch = **b;
  BatchStatus s;
  s.id = batch.id;
  s.frames_done = batch.frames_done;
  s.frames_total = batch.frames.size();
  s.totals = batch.totals;
  s.error = batch.error;
  if (batch.cancelled) {
    s.state = BatchState::cancelled;
  } else if (batch.failed) {
    s.state = BatchState::failed;
  } else if (batch.frames_done == batch.frames.size()) {
    s.state = BatchState::done;
  } else if (batch.running) {
    s.state = BatchState::running;
  } else {
    s.state = BatchState::queued;
  }
  return s;
}

Result<std::vector<std::uint8_t>> BatchManager::frame(const std::string& id, std::size_t n,
                                                      std::string* content_type) const {
  auto b = impl_->find(id);
  if (!b) return b.error();
  fs::path path;
  api::ImageFormat format;
  {
    std::lock_guard lk(impl_->mu);
    const Batch& batch = **b;
    if (n >= batch.frames.size()) {
      return make_error(ErrorCode::not_found,
                        "batch '" + id + "' has " + std::to_string(batch.frames.size()) +
                            " frames (no frame " + std::to_string(n) + ")",
                        "frame");
    }
    if (!batch.frames[n].done) {
      return make_error(ErrorCode::not_found,
                        "frame " + std::to_string(n) + " of batch '" + id + "' is not done yet",
                        "frame");
    }
    format = batch.formats[n];
    path = batch.dir / "frames" / frame_name(n, format);
  }
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  if (content_type) *content_type = api::content_type(format);
  return bytes;
}

Result<std::string> BatchManager::archive(const std::string& id) {
  auto found = impl_->find(id);
  if (!found) return found.error();
  Batch& b = **found;
  std::lock_guard archive_lock(b.archive_mu);
  std::vector<std::pair<std::size_t, FrameRecord>> done;
  pipeline::StageTimings totals;
  std::size_t frames_done = 0;
  {
    std::lock_guard lk(impl_->mu);
    for (std::size_t n = 0; n < b.frames.size(); ++n) {
      if (b.frames[n].done) done.emplace_back(n, b.frames[n]);
    }
    totals = b.totals;
    frames_done = b.frames_done;
  }
  const fs::path path = b.dir / "archive.tar";
  std::error_code ec;
  if (b.archive_frames == frames_done && fs::is_regular_file(path, ec)) return path.string();

  // The archive's size is known before it is written (frames are immutable once there): the
  // quota is checked first, and the bytes are reserved while it is written.
  Impl& m = *impl_;
  const std::int64_t mtime = static_cast<std::int64_t>(std::time(nullptr));
  std::uint64_t need = TarWriter::kEndBytes;
  ojson list = ojson::array();
  for (const auto& [n, record] : done) {
    const std::string name = frame_name(n, b.formats[n]);
    need += TarWriter::member_bytes(file_bytes(b.dir / "frames" / name));
    ojson entry;
    entry["frame"] = n;
    entry["file"] = name;
    entry["queue_ms"] = record.queue_ms;
    entry["timings"] = timings_to_json(record.timings);
    list.push_back(std::move(entry));
  }
  ojson summary;
  summary["batch"] = id;
  summary["frames_done"] = frames_done;
  summary["frames_total"] = b.frames.size();
  summary["frames"] = std::move(list);
  summary["totals"] = timings_to_json(totals);
  const std::string text = summary.dump(2) + "\n";
  need += TarWriter::member_bytes(text.size());
  const std::uint64_t old = file_bytes(path);
  {
    std::lock_guard lk(m.mu);
    if (m.over_quota_locked(need - std::min(need, old))) {
      return make_error(ErrorCode::insufficient_storage,
                        "cannot write the archive of batch '" + id +
                            "': the batch folders are over their quota (" + m.quota_text_locked() +
                            ", the archive needs " + std::to_string(need) + ")");
    }
    m.reserved_bytes += need;
  }
  fs::path tmp = path;
  tmp += ".tmp";
  TarWriter tar(tmp);
  // Releases the reservation; a written archive replaces the old one in the count, unless the
  // batch was removed meanwhile (its folder's bytes were given back then).
  auto settle = [&](bool written) {
    std::lock_guard lk(m.mu);
    m.reserved_bytes -= need;
    const auto it = m.batches.find(id);
    if (written && it != m.batches.end() && it->second.get() == &b && !b.removed) {
      m.used_bytes = m.used_bytes - std::min(m.used_bytes, old) + tar.written();
    }
  };
  auto fail = [&](const Error& e) -> Error {
    ::unlink(tmp.c_str());
    settle(false);
    return make_error(e.code, "cannot write the archive of batch '" + id + "': " + e.message);
  };
  if (auto st = tar.open(); !st) return fail(st.error());
  for (const auto& entry : done) {
    const std::string name = frame_name(entry.first, b.formats[entry.first]);
    auto bytes = read_file(b.dir / "frames" / name);
    if (!bytes) return fail(bytes.error());
    if (auto st = tar.add(name, bytes->data(), bytes->size(), mtime); !st) return fail(st.error());
  }
  if (auto st = tar.add("timings.json", reinterpret_cast<const std::uint8_t*>(text.data()),
                        text.size(), mtime);
      !st) {
    return fail(st.error());
  }
  if (auto st = tar.finish(); !st) return fail(st.error());
  if (::rename(tmp.c_str(), path.c_str()) != 0) return fail(io_error("cannot rename", path, errno));
  settle(true);
  b.archive_frames = frames_done;
  return path.string();
}

Status BatchManager::cancel(const std::string& id) {
  Impl& m = *impl_;
  auto found = m.find(id);
  if (!found) return found.error();
  const auto& b = *found;
  {
    std::lock_guard lk(m.mu);
    if (b->finished()) return {};  // done, failed or already cancelled: nothing to stop
  }
  std::uint64_t bytes = 0;
  {
    std::lock_guard lk(m.mu);
    bytes = b->bytes;
  }
  if (auto st = m.write_state(*b, marker_text("cancelled", bytes), false); !st) {
    return make_error(ErrorCode::io, "cannot cancel batch '" + id + "': " + st.error().message);
  }
  {
    std::lock_guard lk(m.mu);
    b->cancelled = true;
    if (!b->removed) m.finished_at[id] = now_ns();
    if (!b->running) m.queue.erase(std::remove(m.queue.begin(), m.queue.end(), b), m.queue.end());
  }
  m.cv.notify_all();
  return {};
}

Status BatchManager::remove(const std::string& id) {
  Impl& m = *impl_;
  if (!valid_id(id)) return make_error(ErrorCode::not_found, "no such batch", "id");
  auto gone = [&] { return make_error(ErrorCode::not_found, "no batch '" + id + "'", "id"); };
  std::optional<Result<fs::path>> moved;
  bool expired = false;
  {
    // A finished batch the runner does not hold goes at once, without loading its details.
    std::lock_guard lk(m.mu);
    if (m.removing.count(id)) return gone();
    expired = m.expired_locked(id, now_ns());
    const auto it = m.batches.find(id);
    const bool running = it != m.batches.end() && it->second->running;
    const bool finished =
        it != m.batches.end() ? it->second->finished() : m.finished_at.count(id) > 0;
    if (finished && !running) moved = m.detach_locked(id);
  }
  if (!moved) return m.remove_loaded(id);
  if (!*moved) return moved->error();
  m.discard(**moved);
  // An expired batch was already gone for GET: DELETE says so too.
  if (expired) return gone();
  return {};
}

std::size_t BatchManager::batches_pending() const {
  std::lock_guard lk(impl_->mu);
  return impl_->queue.size();
}

std::uint64_t BatchManager::disk_bytes() const {
  std::lock_guard lk(impl_->mu);
  return impl_->used_bytes;
}

}  // namespace terrell::service
