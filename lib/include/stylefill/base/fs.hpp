#pragma once
// File helpers shared by every module: whole-file reads and crash-safe writes.

#include <string>

#include "stylefill/base/result.hpp"

namespace stylefill {

// Reads a whole file into memory; refuses files over `max_bytes`.
Result<std::string> read_file(const std::string& path, std::size_t max_bytes = std::size_t{1} << 30);

// Writes `data` to `path` so that a crash leaves either the old file or the new one:
// a temporary file in the same folder, fsync, rename, fsync of the folder.
Status write_file_atomic(const std::string& path, const std::string& data);

}  // namespace stylefill
