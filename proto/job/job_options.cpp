#include "job/job_options.h"

#include <string>

#include "errors/errors.h"

namespace stipple {
namespace {

template <typename T>
T integer_field(const nlohmann::json& j, const char* name, T lo, T hi, T fallback) {
  auto it = j.find(name);
  if (it == j.end()) return fallback;
  if (!it->is_number_integer()) {
    throw InvalidInput(std::string("option '") + name + "' must be an integer");
  }
  // Compare in the widest types so that huge or negative values cannot wrap.
  if (it->is_number_unsigned()) {
    auto v = it->get<uint64_t>();
    if (v > static_cast<uint64_t>(hi) || (lo > T{0} && v < static_cast<uint64_t>(lo))) {
      throw InvalidInput(std::string("option '") + name + "' must be in [" + std::to_string(lo) +
                         ", " + std::to_string(hi) + "]");
    }
    return static_cast<T>(v);
  }
  auto v = it->get<int64_t>();
  if (v < static_cast<int64_t>(lo) ||
      (hi <= static_cast<T>(INT64_MAX) && v > static_cast<int64_t>(hi))) {
    throw InvalidInput(std::string("option '") + name + "' must be in [" + std::to_string(lo) +
                       ", " + std::to_string(hi) + "]");
  }
  return static_cast<T>(v);
}

}  // namespace

JobOptions job_options_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw InvalidInput("options must be a JSON object");
  static const char* known[] = {"points", "seed", "threads", "method", "lossless", "relaxation"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) throw InvalidInput("unknown option '" + it.key() + "'");
  }
  JobOptions o;
  o.points = integer_field<int64_t>(j, "points", 100, 20000000, o.points);
  o.seed = integer_field<uint64_t>(j, "seed", 0, UINT64_MAX, o.seed);
  o.threads = integer_field<int>(j, "threads", 0, 256, o.threads);
  if (auto it = j.find("method"); it != j.end()) {
    if (!it->is_string()) throw InvalidInput("option 'method' must be a string");
    o.method = it->get<std::string>();
    if (o.method != "graph" && o.method != "simplification") {
      throw InvalidInput("option 'method' must be \"graph\" or \"simplification\"");
    }
  }
  if (auto it = j.find("lossless"); it != j.end()) {
    if (!it->is_boolean()) throw InvalidInput("option 'lossless' must be true or false");
    o.lossless = it->get<bool>();
  }
  if (auto it = j.find("relaxation"); it != j.end()) {
    if (!it->is_string() || (*it != "ours" && *it != "paper"))
      throw InvalidInput("option 'relaxation' must be \"ours\" or \"paper\"");
    o.relaxation = it->get<std::string>();
  }
  return o;
}

nlohmann::json to_json(const JobOptions& o) {
  nlohmann::json j = {{"points", o.points},
                      {"seed", o.seed},
                      {"threads", o.threads},
                      {"method", o.method},
                      {"lossless", o.lossless}};
  if (o.relaxation != "ours") j["relaxation"] = o.relaxation;
  return j;
}

}  // namespace stipple
