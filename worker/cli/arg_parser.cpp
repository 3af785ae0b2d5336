#include "cli/arg_parser.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "errors/errors.h"

namespace stipple::cli {
namespace {

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

ArgParser::ArgParser(const Args& args, const std::vector<std::string>& options,
                     const std::vector<std::string>& flags) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && (std::isdigit(a[1]) || a[1] == '.'))) {
      std::string name = a;
      std::string value;
      bool inline_value = false;
      if (auto eq = a.find('='); eq != std::string::npos) {
        name = a.substr(0, eq);
        value = a.substr(eq + 1);
        inline_value = true;
      }
      if (contains(flags, name) && !inline_value) {
        flags_set_.push_back(name);
      } else if (contains(options, name)) {
        if (!inline_value) {
          if (i + 1 >= args.size()) throw InvalidInput("option " + name + " needs a value");
          value = args[++i];
        }
        values_.emplace_back(name, value);
      } else {
        throw InvalidInput("unknown option " + name);
      }
    } else {
      positional_.push_back(a);
    }
  }
}

std::optional<std::string> ArgParser::get(const std::string& name) const {
  std::optional<std::string> out;
  for (const auto& [k, v] : values_)
    if (k == name) out = v;  // the last one wins, as in most tools
  return out;
}

bool ArgParser::has(const std::string& name) const { return contains(flags_set_, name); }

int64_t ArgParser::get_int(const std::string& name, int64_t fallback, int64_t lo,
                           int64_t hi) const {
  auto s = get(name);
  if (!s) return fallback;
  int64_t v = 0;
  auto [end, ec] = std::from_chars(s->data(), s->data() + s->size(), v);
  if (ec != std::errc() || end != s->data() + s->size() || v < lo || v > hi) {
    throw InvalidInput("option " + name + " must be an integer in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "], got '" + *s + "'");
  }
  return v;
}

uint64_t ArgParser::get_uint(const std::string& name, uint64_t fallback) const {
  auto s = get(name);
  if (!s) return fallback;
  uint64_t v = 0;
  auto [end, ec] = std::from_chars(s->data(), s->data() + s->size(), v);
  if (ec != std::errc() || end != s->data() + s->size()) {
    throw InvalidInput("option " + name + " must be a non-negative integer, got '" + *s + "'");
  }
  return v;
}

double ArgParser::get_double(const std::string& name, double fallback, double lo,
                             double hi) const {
  auto s = get(name);
  if (!s) return fallback;
  double v = 0;
  auto [end, ec] = std::from_chars(s->data(), s->data() + s->size(), v);
  if (ec != std::errc() || end != s->data() + s->size() || !std::isfinite(v) || v < lo ||
      v > hi) {
    throw InvalidInput("option " + name + " must be a number in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "], got '" + *s + "'");
  }
  return v;
}

}  // namespace stipple::cli
