// Terrell service: a batch's folder on disk, what its files are named and what its state marker
// says.
//
// <data-dir>/batches/<id>/
//   request.json             the body as received (BatchBody::source_json)
//   spec.json                what the runner needs (batch_spec.h): the scene's file list and
//                            every frame as the api's render JSON
//   environment.bin          the frames' environment background, when they have one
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
//   archive.tar              only in folders of earlier versions, which wrote the archive
//                            here (it is streamed now); counted while it is there
// A batch folder is written as "<id>.tmp" and renamed, so it is complete or absent. A removed
// batch's folder is first renamed to "<id>.del" (gone from the id's name at once, under the
// manager's lock), then deleted; start() finishes any removal a crash interrupted.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "api/render_request.h"

namespace terrell::service {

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
std::string marker_text(std::string state, std::uint64_t bytes);

// The marker of the batch folder `dir`; Marker::none when it has none (queued or running).
StateMarker read_marker(const std::filesystem::path& dir);

// A finished batch's bytes: its marker's count, the marker and the archive (the folder is
// walked only for a marker without a count).
std::uint64_t finished_bytes(const std::filesystem::path& dir, const StateMarker& marker);

// What a marker counts: the folder's files but the marker and the archive.
std::uint64_t content_bytes(const std::filesystem::path& dir);

// A name ending in `suffix` (".tmp", ".del") after at least one other character.
bool has_suffix(const std::string& name, const char* suffix);

// A new batch id: "b-" and 32 random hex digits.
std::string new_id();
// Ids reach the file system as folder names: only [0-9a-z-], bounded, starting with "b-".
bool valid_id(const std::string& id);
// A scene file key becomes a path under scene/: relative, '/' separated, no "." or ".."
// components, no empty components, backslashes or control characters.
bool safe_key(const std::string& key);

// frames/frame_000000.png (or .exr) and frames/frame_000000.json, for frame n.
std::string frame_name(std::size_t n, api::ImageFormat format);
std::string frame_json_name(std::size_t n);

// Now, in ns since the epoch: creation times and state markers' mtimes (the TTL).
std::int64_t now_ns();

}  // namespace terrell::service
