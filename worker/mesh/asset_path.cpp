#include "mesh/asset_path.h"

#include <system_error>

#include "errors/errors.h"
#include "mesh/mesh_prescan.h"

namespace stipple::mesh_input {

namespace fs = std::filesystem;

std::optional<fs::path> find_asset(const fs::path& base, std::string_view name,
                                   std::string_view what, const std::string& source) {
  const std::string shown = excerpt(name, 200);
  auto refuse = [&](const std::string& why) {
    throw InvalidInput(source + ": " + std::string(what) + " '" + shown + "' " + why);
  };
  std::string n(name);
  for (char& c : n)
    if (c == '\\') c = '/';
  if (n.empty()) refuse("is empty");
  if (n.find('\0') != std::string::npos) refuse("holds a NUL byte");
  if (n[0] == '/' || (n.size() >= 2 && n[1] == ':'))
    refuse("is an absolute path (names must stay inside the mesh's folder)");
  fs::path p = base;
  size_t i = 0;
  while (i <= n.size()) {
    const size_t j = std::min(n.find('/', i), n.size());
    const std::string part = n.substr(i, j - i);
    i = j + 1;
    if (part.empty() || part == ".") continue;
    if (part == "..") refuse("leaves the mesh's folder ('..' is not allowed)");
    p /= part;
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec || !fs::exists(st)) return std::nullopt;
    if (fs::is_symlink(st)) refuse("is or passes through a symbolic link");
  }
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(p, ec))) refuse("is not a regular file");
  return p;
}

fs::path resolve_asset(const fs::path& base, std::string_view name, std::string_view what,
                       const std::string& source) {
  std::optional<fs::path> p = find_asset(base, name, what, source);
  if (!p) {
    throw InvalidInput(source + ": " + std::string(what) + " '" + excerpt(name, 200) +
                       "' does not exist");
  }
  return *p;
}

}  // namespace stipple::mesh_input
