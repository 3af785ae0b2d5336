#pragma once
// Job options: the contract between the API, the queue, the CLI and the engine. Parsing validates
// every field and throws InvalidInput naming the bad one; unknown fields are refused.
#include <cstdint>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace stipple {

// One object of a scene (issue 10, proto/scene-format.md "Per-object options"), by its name.
struct ObjectOptions {
  // The object's own point count, [0, 20,000,000]; -1 (not given): a share of the rest by area.
  // Below the scene's floor of 100 points an object is built with 100.
  int64_t points = -1;
  // The object's default style in the results: "stippled", "transparent", "shaded" or "hidden";
  // empty (not given): stippled, and scene.json names no style.
  std::string style;
};

// The styles an object may have, in the order the messages name them.
inline constexpr const char* kObjectStyles[] = {"stippled", "transparent", "shaded", "hidden"};

struct JobOptions {
  // Approximate total number of points in the hierarchy. Range [100, 20,000,000].
  int64_t points = 100000;
  // Seed of every random choice; the same seed, input and options give the same bytes.
  uint64_t seed = 1;
  // Worker threads; 0 = all cores. Never changes the output.
  int threads = 0;
  // "graph" (the paper's graph-based relaxation) or "simplification" (the RTA baseline).
  std::string method = "graph";
  // Store float32 values exactly in the Draco files instead of quantizing.
  bool lossless = false;
  // Method "graph" only: "ours" (the engine's departures, docs/ALGORITHM.md) or "paper" (the
  // paper as written: token rule on every level, 64 working faces per point, no polish). Written
  // by to_json only when not "ours", so existing jobs and outputs keep their bytes.
  std::string relaxation = "ours";
  // Scenes only: per-object points and styles, keyed by object name (at most 4096 names of at
  // most 1024 bytes each; the named points sum to at most 20,000,000). Which names exist is known
  // only once the scene is read: build_scene() fails naming the known objects. Written by to_json
  // only when not empty.
  std::map<std::string, ObjectOptions> objects;
};

// Throws InvalidInput when a field is of the wrong type, out of range, or unknown.
JobOptions job_options_from_json(const nlohmann::json& j);
nlohmann::json to_json(const JobOptions& o);

// At most `n` bytes of `s` (then "..."), never cutting a UTF-8 sequence: untrusted names quoted
// in messages, which become JSON text.
std::string clipped(const std::string& s, size_t n);

}  // namespace stipple
