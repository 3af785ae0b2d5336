#pragma once
// Deterministic random numbers for the engine: splitmix64 seeding and xoshiro256**, with uniform
// doubles built from the top 53 bits (std::uniform_*_distribution is implementation-defined, so the
// same seed would give different bytes on different standard libraries).
#include <cstdint>

namespace stipple {

inline uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A seed for one purpose of one level, so that changing one stage never shifts another's stream.
inline uint64_t derive_seed(uint64_t seed, uint64_t level, uint64_t purpose) {
  uint64_t s = seed;
  uint64_t a = splitmix64(s);
  s = a ^ (level * 0xD1B54A32D192ED03ull);
  uint64_t b = splitmix64(s);
  s = b ^ (purpose * 0x8CB92BA72F3D8DD7ull);
  return splitmix64(s);
}

// Stateless hash of two integers to 64 bits (for per-item random choices independent of order).
inline uint64_t hash64(uint64_t a, uint64_t b) {
  uint64_t s = a ^ (b * 0x9E3779B97F4A7C15ull);
  splitmix64(s);
  return splitmix64(s);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t s = seed;
    for (auto& w : s_) w = splitmix64(s);
  }
  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1).
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  // Uniform in [0, n), n > 0 (Lemire's multiply-shift; bias < n / 2^64, irrelevant here).
  uint64_t below(uint64_t n) { return uint64_t((__uint128_t(next()) * n) >> 64); }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace stipple
