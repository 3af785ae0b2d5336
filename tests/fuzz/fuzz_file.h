#pragma once
// The readers under fuzz take a path, as the worker calls them: each input goes to one scratch
// file per process (in $TMPDIR), rewritten for every run.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace stipple::fuzz {

inline std::filesystem::path scratch_file(const std::uint8_t* data, std::size_t size,
                                          const char* extension) {
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("stipple-fuzz-" + std::to_string(::getpid()) + extension);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return path;
}

}  // namespace stipple::fuzz
