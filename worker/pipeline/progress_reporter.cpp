#include "pipeline/progress_reporter.h"

#include <algorithm>

namespace stipple {

void StageClock::begin(const std::string& stage) {
  if (!stage_.empty()) end();
  stage_ = stage;
  start_ = Clock::now();
  report(0.0);
}

void StageClock::report(double fraction) const {
  if (progress_ && !stage_.empty()) progress_(stage_, std::clamp(fraction, 0.0, 1.0));
}

void StageClock::end() {
  if (stage_.empty()) return;
  report(1.0);
  double s = std::chrono::duration<double>(Clock::now() - start_).count();
  seconds_.emplace_back(stage_, s);
  stage_.clear();
}

}  // namespace stipple
