#pragma once
// The options of one `stipple` command, parsed by the programs' one parser (cli/flags.h, CLI11):
// `--name value` and `--name=value`, a generated --help; unknown options, missing values and
// numbers that do not parse completely are InvalidInput with a one-line message. A command adds
// an option by naming it in `options` (takes a value) or `flags` (takes none) and reading it.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"

namespace stipple::cli {

class ArgParser {
 public:
  // `flags` take no value; `options` take one. Everything else is a positional argument.
  // `usage` is printed above the options by --help (then help_requested() is true).
  ArgParser(const Args& args, const std::vector<std::string>& options,
            const std::vector<std::string>& flags, const std::string& usage = "");

  bool help_requested() const { return help_; }
  const std::vector<std::string>& positional() const { return positional_; }
  std::optional<std::string> get(const std::string& name) const;
  bool has(const std::string& name) const;
  int64_t get_int(const std::string& name, int64_t fallback, int64_t lo, int64_t hi) const;
  uint64_t get_uint(const std::string& name, uint64_t fallback) const;
  double get_double(const std::string& name, double fallback, double lo, double hi) const;

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> flags_set_;
  std::vector<std::string> positional_;
  bool help_ = false;
};

}  // namespace stipple::cli
