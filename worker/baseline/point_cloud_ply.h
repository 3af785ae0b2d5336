#pragma once
// Reads the points of any PLY file (ours, Open3D's, MeshLab's...) for `stipple measure`: the
// `vertex` element's x, y, z in file order and, when present, its `level` property. Other
// properties and elements are skipped.
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace stipple {

struct PointCloud {
  std::vector<std::array<float, 3>> position;
  std::vector<int32_t> level;  // empty when the file has no `level` property
};

// ascii, binary_little_endian and binary_big_endian; any numeric property type. Counts in the
// header are checked against the bytes present before anything is allocated. Throws InvalidInput
// "<path>: <problem>" for a missing, truncated or malformed file, one without a vertex element with
// x, y, z, or with a non-finite coordinate.
PointCloud read_point_cloud_ply(const std::filesystem::path& path);

// The levels `stipple measure` uses for a point set without levels: halving prefixes of the file
// order (the first ceil(n / 2^k) points have level >= k, the top level keeps >= 10 points).
std::vector<int32_t> halving_prefix_levels(size_t n);

}  // namespace stipple
