#pragma once
// The readers under fuzz take a path, as the worker calls them: each input goes to one scratch
// file per process, rewritten for every run, in /dev/shm when there is one (memory: no disk
// writes per input), else in $TMPDIR.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace stipple::fuzz {

inline std::filesystem::path scratch_dir() {
  std::error_code ec;
  if (std::filesystem::is_directory("/dev/shm", ec)) return "/dev/shm";
  return std::filesystem::temp_directory_path();
}

inline std::filesystem::path scratch_file(const std::uint8_t* data, std::size_t size,
                                          const char* extension) {
  static const std::filesystem::path path =
      scratch_dir() / ("stipple-fuzz-" + std::to_string(::getpid()) + extension);
  // Removed when the fuzzer exits normally (-runs, -max_total_time).
  static const struct Remover {
    ~Remover() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  } remover;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return path;
}

}  // namespace stipple::fuzz
