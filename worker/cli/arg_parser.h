#pragma once
// A strict parser for `--name value` options: unknown options, missing values and numbers that do
// not parse completely are InvalidInput with a one-line message.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"

namespace stipple::cli {

class ArgParser {
 public:
  // `flags` take no value; `options` take one. Everything else is a positional argument.
  ArgParser(const Args& args, const std::vector<std::string>& options,
            const std::vector<std::string>& flags);

  const std::vector<std::string>& positional() const { return positional_; }
  std::optional<std::string> get(const std::string& name) const;
  bool has(const std::string& name) const;
  int64_t get_int(const std::string& name, int64_t fallback, int64_t lo, int64_t hi) const;
  uint64_t get_uint(const std::string& name, uint64_t fallback) const;
  double get_double(const std::string& name, double fallback, double lo, double hi) const;

 private:
  std::vector<std::pair<std::string, std::string>> values_;
  std::vector<std::string> flags_set_;
  std::vector<std::string> positional_;
};

}  // namespace stipple::cli
