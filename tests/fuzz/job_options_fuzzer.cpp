// libFuzzer target: the job options parser (proto/job/job_options.*) on any JSON text. Options it
// accepts must survive to_json and parse back to the same values.
#include <cstdint>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "errors/errors.h"
#include "job/job_options.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, false);
  if (j.is_discarded()) return 0;
  stipple::JobOptions o;
  try {
    o = stipple::job_options_from_json(j);
  } catch (const stipple::InvalidInput&) {
    return 0;
  }
  const stipple::JobOptions back = stipple::job_options_from_json(stipple::to_json(o));
  if (back.points != o.points || back.seed != o.seed || back.threads != o.threads ||
      back.method != o.method || back.lossless != o.lossless)
    std::abort();
  return 0;
}
