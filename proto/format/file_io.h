#pragma once
// Whole-file reads and atomic writes for every file the engine and the server produce.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <ostream>
#include <span>
#include <vector>

namespace stipple {

// Writes `path` through a temporary file beside it that is renamed into place, so readers never see
// half a file. `write` fills the stream. Internal on any failure (the temporary is removed).
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(std::ostream&)>& write);

// Writes `bytes` to `path` through a temporary file renamed into place. Internal on failure.
void write_file_atomically(const std::filesystem::path& path, std::span<const char> bytes);
// Reads a whole file; InvalidInput "<path>: ..." when missing or unreadable, or larger than
// `max_bytes`.
std::vector<char> read_whole_file(const std::filesystem::path& path,
                                  uint64_t max_bytes = uint64_t{1} << 34);

}  // namespace stipple
