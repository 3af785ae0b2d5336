#include "cli/arg_parser.h"

#include "cli/flags.h"

namespace stipple::cli {

ArgParser::ArgParser(const Args& args, const std::vector<std::string>& options,
                     const std::vector<std::string>& flags, const std::string& usage) {
  CLI::App app{usage};
  flags::configure(app);
  for (const std::string& name : options) {
    app.add_option_function<std::string>(name,
                                         [this, name](const std::string& v) { values_[name] = v; });
  }
  for (const std::string& name : flags) {
    if (name == "--help") continue;  // CLI11's own (-h, --help)
    app.add_flag_callback(name, [this, name] { flags_set_[name] = true; });
  }
  app.add_option("args", positional_)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->group("");  // the usage line names them
  help_ = !flags::parse(app, args);
}

std::optional<std::string> ArgParser::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;  // the last one given wins, as in most tools
}

bool ArgParser::has(const std::string& name) const {
  return name == "--help" ? help_ : flags_set_.count(name) > 0;
}

int64_t ArgParser::get_int(const std::string& name, int64_t fallback, int64_t lo,
                           int64_t hi) const {
  auto s = get(name);
  return s ? flags::parse_int(name, *s, lo, hi) : fallback;
}

uint64_t ArgParser::get_uint(const std::string& name, uint64_t fallback) const {
  auto s = get(name);
  return s ? flags::parse_uint(name, *s) : fallback;
}

double ArgParser::get_double(const std::string& name, double fallback, double lo, double hi) const {
  auto s = get(name);
  return s ? flags::parse_double(name, *s, lo, hi) : fallback;
}

}  // namespace stipple::cli
