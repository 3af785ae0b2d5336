// The Khronos glTF validator (npm gltf-validator, run by support/validate_gltf.mjs) over files we
// wrote. The including test target defines STIPPLE_NODE_BIN, STIPPLE_WEB_CLIENT and
// STIPPLE_VALIDATE_GLTF (tests/CMakeLists.txt).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace stipple::test {

inline constexpr const char* kNoGltfValidator =
    "node or web_client/node_modules/gltf-validator missing (npm ci in web_client)";

// Whether node and the validator package are there (a test skips with kNoGltfValidator without).
inline bool gltf_validator_available() {
  const std::string node = STIPPLE_NODE_BIN;
  return !node.empty() && std::filesystem::exists(std::filesystem::path(STIPPLE_WEB_CLIENT) /
                                                  "node_modules" / "gltf-validator");
}

struct GltfValidation {
  int status = -1;     // the validator's exit status: 0 when every file has 0 errors
  std::string report;  // one line per file: "NAME: E errors, W warnings ..."
};

// Validates `files`; the report is also left in `report_file`.
inline GltfValidation validate_gltf(const std::vector<std::filesystem::path>& files,
                                    const std::filesystem::path& report_file) {
  std::string cmd = "'" + std::string(STIPPLE_NODE_BIN) + "' '" STIPPLE_VALIDATE_GLTF "' '" +
                    std::string(STIPPLE_WEB_CLIENT) + "'";
  for (const auto& f : files) cmd += " '" + f.string() + "'";
  cmd += " > '" + report_file.string() + "' 2>&1";
  GltfValidation v;
  v.status = std::system(cmd.c_str());
  std::ifstream in(report_file);
  v.report.assign(std::istreambuf_iterator<char>(in), {});
  return v;
}

}  // namespace stipple::test
