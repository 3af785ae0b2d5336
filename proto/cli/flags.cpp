#include "cli/flags.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "errors/errors.h"

namespace stipple::flags {
namespace {

std::string range(double lo, double hi) {
  std::ostringstream s;
  s << "[" << lo << ", " << hi << "]";
  return s.str();
}

// What CLI11 left over: the first unknown option, or the first stray argument.
void refuse_remaining(const CLI::App& app) {
  const std::vector<std::string> rest = app.remaining();
  if (rest.empty()) return;
  const std::string& a = rest.front();
  if (a.size() > 1 && a[0] == '-') {
    const std::string name = a.substr(0, a.find('='));
    throw InvalidInput("unknown option " + name + " (see --help)");
  }
  throw InvalidInput("unexpected argument '" + a + "' (see --help)");
}

}  // namespace

int64_t parse_int(const std::string& flag, const std::string& text, int64_t lo, int64_t hi) {
  int64_t v = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end || v < lo || v > hi) {
    throw InvalidInput(flag + " must be an integer in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "], got '" + text + "'");
  }
  return v;
}

uint64_t parse_uint(const std::string& flag, const std::string& text) {
  uint64_t v = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw InvalidInput(flag + " must be a non-negative integer, got '" + text + "'");
  }
  return v;
}

double parse_double(const std::string& flag, const std::string& text, double lo, double hi) {
  double v = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end || !std::isfinite(v) || v < lo || v > hi) {
    throw InvalidInput(flag + " must be a number in " + range(lo, hi) + ", got '" + text + "'");
  }
  return v;
}

uint64_t parse_size(const std::string& flag, std::string text) {
  uint64_t mult = 1;
  if (!text.empty()) {
    const char s = char(std::toupper(static_cast<unsigned char>(text.back())));
    if (s == 'K' || s == 'M' || s == 'G') {
      mult = s == 'K' ? 1ull << 10 : s == 'M' ? 1ull << 20 : 1ull << 30;
      text.pop_back();
    }
  }
  return uint64_t(parse_int(flag, text, 1, int64_t(1) << 40)) * mult;
}

void configure(CLI::App& app) {
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.allow_extras(true);  // parse() names the first unknown option itself, in one line
}

bool parse(CLI::App& app, const std::vector<std::string>& args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 pops from the back
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return false;
  } catch (const CLI::ArgumentMismatch& e) {  // "--port: 1 required INT missing"
    const std::string what = e.what();
    throw InvalidInput(what.substr(0, what.find(':')) + " needs a value");
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    throw InvalidInput(what);
  }
  refuse_remaining(app);
  return true;
}

bool parse(CLI::App& app, int argc, const char* const* argv) {
  return parse(app, std::vector<std::string>(argv + std::min(argc, 1), argv + argc));
}

}  // namespace stipple::flags
