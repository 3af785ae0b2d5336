#pragma once
// Internal to stipple_preview: files are written under "<path>.tmp" and renamed into place, so a
// reader never sees half a file.
#include <filesystem>
#include <string>
#include <system_error>

#include "errors/errors.h"

namespace stipple::preview::detail {

inline std::filesystem::path temp_path(const std::filesystem::path& path) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  return tmp;
}

// Renames temp_path(path) to path; removes it and throws Internal "<path>: cannot write <what>"
// when that fails.
inline void commit_temp(const std::filesystem::path& path, const std::string& what) {
  const std::filesystem::path tmp = temp_path(path);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Internal(path.string() + ": cannot write " + what + ": rename failed");
  }
}

}  // namespace stipple::preview::detail
