#pragma once
// Internal to the tile codec (hierarchy_tiles.cpp, hierarchy_tiles_read.cpp): the attribute layout
// of a tile and the constants both sides share.
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "format/draco_codec.h"

namespace stipple {

inline constexpr const char* kTileFormatName = "stipple-tile";
inline constexpr const char* kTileIndexFormatName = "stipple-tiles";
// 2: no per-point hierarchy index (version 1, the first slice's, had one; never released).
inline constexpr int kTileFormatVersion = 2;
inline constexpr int kMaxTileLevel = 1023;
// Float rounding in Draco's dequantization (float32 arithmetic), relative to the range.
inline constexpr double kFloatSlack = 1e-6;

// Unique id = index. Optional albedo (uint8 x1) and colour (uint8 x3) follow, as in hierarchy.drc.
inline constexpr int kTileAttributeCount = 4;
inline const draco_codec::AttributeSpec kTileAttributes[kTileAttributeCount] = {
    {draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, "position"},
    {draco::GeometryAttribute::NORMAL, draco::DT_FLOAT32, 3, "normal"},
    {draco::GeometryAttribute::GENERIC, draco::DT_FLOAT32, 1, "radius"},
    {draco::GeometryAttribute::GENERIC, draco::DT_INT32, 1, "level"},
};

// The stated angle bound of Draco's octahedral normals with `bits` (measured 0.235 degrees at 10
// bits; the error halves with every further bit), with a margin.
inline double normal_error_bound_deg(int bits) { return 0.3 * double(1 << 10) / double(1 << bits); }

// The shortest decimal that reads back as `f`, as a double (index.json carries floats in at most
// 9 digits, and a reader's float(value) is `f` again).
inline double short_decimal(float f) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf - 1, f);
  *r.ptr = 0;
  return std::strtod(buf, nullptr);
}

// An error bound written short: the smallest short float decimal that is still >= x.
inline double short_bound(double x) {
  float f = float(x);
  while (short_decimal(f) < x) f = std::nextafter(f, HUGE_VALF);
  return short_decimal(f);
}

}  // namespace stipple
