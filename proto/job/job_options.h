#pragma once
// Job options: the contract between the API, the queue, the CLI and the engine. Parsing validates
// every field and throws InvalidInput naming the bad one; unknown fields are refused.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace stipple {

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
};

// Throws InvalidInput when a field is of the wrong type, out of range, or unknown.
JobOptions job_options_from_json(const nlohmann::json& j);
nlohmann::json to_json(const JobOptions& o);

}  // namespace stipple
