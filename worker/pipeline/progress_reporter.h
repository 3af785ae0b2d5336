#pragma once
// Maps the engine's per-stage progress onto one ProgressFn, and times the stages for stats.json.
#include <chrono>
#include <string>
#include <vector>

#include "pipeline/pipeline.h"

namespace stipple {

class StageClock {
 public:
  explicit StageClock(const ProgressFn& progress) : progress_(progress) {}

  // Starts a stage (ends the previous one) and reports fraction 0.
  void begin(const std::string& stage);
  // Reports progress inside the current stage.
  void report(double fraction) const;
  // Ends the current stage, reports fraction 1 and records its seconds.
  void end();

  // (stage, seconds) in the order they ran.
  const std::vector<std::pair<std::string, double>>& seconds() const { return seconds_; }

 private:
  using Clock = std::chrono::steady_clock;
  const ProgressFn& progress_;
  std::string stage_;
  Clock::time_point start_{};
  std::vector<std::pair<std::string, double>> seconds_;
};

}  // namespace stipple
