// Terrell service: whole files through POSIX calls: written (created or truncated, fsync on
// request), written atomically (a temporary name, then a rename: the file is whole or absent),
// read back, and the sizes the batch quota counts. Errors are ErrorCode::io (not_found for a
// missing file when reading) and say what failed, never the path: clients see them. The log
// (stderr) gets the path, for the operator.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "renderer/core/result.h"

namespace terrell::service {

// "<what>: <errno text>", after logging "terrell: <what> '<path>': <errno text>".
Error io_error(const std::string& what, const std::filesystem::path& path, int e);

// Writes the whole file (created or truncated); fsync when `sync`.
Status write_file(const std::filesystem::path& path, const void* data, std::size_t size, bool sync);
Status write_file(const std::filesystem::path& path, const std::string& text, bool sync);

// Writes to "<path>.tmp" and renames: the file is whole or absent.
Status write_file_atomic(const std::filesystem::path& path, const void* data, std::size_t size,
                         bool sync);
Status write_file_atomic(const std::filesystem::path& path, const std::string& text, bool sync);

// The whole file; not_found when it does not exist.
Result<std::vector<std::uint8_t>> read_file(const std::filesystem::path& path);
Result<std::string> read_file_text(const std::filesystem::path& path);

// The whole of a file a user named (a scene, a batch, an image), read so that it can neither
// block nor read without bound: refused before it is opened when it is not a regular file (a
// FIFO, a device, a socket, a folder), refused before it is read when it lives on a kernel
// pseudo file system (procfs, sysfs, debugfs, ...: their "regular" files report size 0 and some
// block) or is larger than max_bytes, and refused when it holds more than its size said. It is
// opened non-blocking, so a file swapped for a FIFO after the check does not block either.
// Errors say what, not the path (the caller names it): not_found, io, limit_exceeded.
Result<std::vector<std::uint8_t>> read_regular_file(const std::filesystem::path& path,
                                                    std::uint64_t max_bytes);

// The sizes of the regular files under `dir` (what the quota counts: file sizes, not blocks;
// links are not followed). Walks the folder: used for a folder being removed or an unfinished
// batch, not for every finished batch at start (their markers carry the count).
std::uint64_t folder_bytes(const std::filesystem::path& dir);

// The size of one file, 0 when absent.
std::uint64_t file_bytes(const std::filesystem::path& path);

// Makes the renames into `dir` durable (best effort).
void sync_dir(const std::filesystem::path& dir);

}  // namespace terrell::service
