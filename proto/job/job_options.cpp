#include "job/job_options.h"

#include <algorithm>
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

ObjectOptions object_options_from_json(const std::string& name, const nlohmann::json& j) {
  const std::string where = "option 'objects': object '" + clipped(name, 80) + "'";
  if (!j.is_object()) throw InvalidInput(where + " must be a JSON object");
  ObjectOptions o;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() == "points") {
      if (!it->is_number_integer() || (!it->is_number_unsigned() && it->get<int64_t>() < 0) ||
          (it->is_number_unsigned() && it->get<uint64_t>() > 20000000))
        throw InvalidInput(where + ": 'points' must be an integer in [0, 20000000]");
      o.points = it->get<int64_t>();
    } else if (it.key() == "style") {
      bool ok = false;
      for (const char* s : kObjectStyles) ok = ok || (it->is_string() && *it == s);
      if (!ok)
        throw InvalidInput(where +
                           ": 'style' must be one of stippled, transparent, shaded, hidden");
      o.style = it->get<std::string>();
    } else {
      throw InvalidInput(where + ": unknown field '" + clipped(it.key(), 80) + "'");
    }
  }
  return o;
}

std::map<std::string, ObjectOptions> objects_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw InvalidInput("option 'objects' must be a JSON object of object names");
  if (j.size() > 4096) throw InvalidInput("option 'objects' names more than 4096 objects");
  std::map<std::string, ObjectOptions> out;
  int64_t named = 0;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key().size() > 1024)
      throw InvalidInput("option 'objects': an object name is longer than 1024 bytes");
    ObjectOptions o = object_options_from_json(it.key(), it.value());
    named += std::max<int64_t>(o.points, 0);
    if (named > 20000000)
      throw InvalidInput("option 'objects': the objects' points sum to more than 20000000");
    out.emplace(it.key(), std::move(o));
  }
  return out;
}

}  // namespace

std::string clipped(const std::string& s, size_t n) {
  if (s.size() <= n) return s;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n) + "...";
}

JobOptions job_options_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw InvalidInput("options must be a JSON object");
  static const char* known[] = {"points",   "seed",       "threads", "method",
                                "lossless", "relaxation", "objects"};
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
  if (auto it = j.find("objects"); it != j.end()) o.objects = objects_from_json(*it);
  return o;
}

nlohmann::json to_json(const JobOptions& o) {
  nlohmann::json j = {{"points", o.points},
                      {"seed", o.seed},
                      {"threads", o.threads},
                      {"method", o.method},
                      {"lossless", o.lossless}};
  if (o.relaxation != "ours") j["relaxation"] = o.relaxation;
  if (!o.objects.empty()) {
    nlohmann::json objects = nlohmann::json::object();
    for (const auto& [name, object] : o.objects) {
      nlohmann::json e = nlohmann::json::object();
      if (object.points >= 0) e["points"] = object.points;
      if (!object.style.empty()) e["style"] = object.style;
      objects[name] = e;
    }
    j["objects"] = objects;
  }
  return j;
}

}  // namespace stipple
