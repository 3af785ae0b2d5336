#pragma once
// The one argument parser of `stipple`, `stipple-server` and `stipple-worker`: CLI11 (`--x v` and
// `--x=v`, a generated --help) with the number rules and error lines of all three. Every parse
// error is an InvalidInput of one line naming the option, so the programs' exit codes stay those
// of errors/errors.h (2). A program declares its flags as a table, one line per flag:
//
//   CLI::App app{"stipple-worker: claims jobs and runs them", "stipple-worker"};
//   flags::add_int(app, "--threads", p.threads, 0, 256, "engine threads (0: all cores)");
//   app.add_option("--data", p.data_dir, "the data directory")->required();
//   if (!flags::parse(app, argc, argv)) return 0;  // --help was printed
#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace stipple::flags {

// `text` as a whole integer in [lo, hi], else InvalidInput
// "FLAG must be an integer in [lo, hi], got 'text'".
int64_t parse_int(const std::string& flag, const std::string& text, int64_t lo, int64_t hi);
// `text` as a whole non-negative integer (all of uint64), else InvalidInput.
uint64_t parse_uint(const std::string& flag, const std::string& text);
// `text` as a whole finite number in [lo, hi], else InvalidInput.
double parse_double(const std::string& flag, const std::string& text, double lo, double hi);
// "512M", "100000", "2G" (K, M, G: powers of 1024) -> bytes, 1 to 2^40 units.
uint64_t parse_size(const std::string& flag, std::string text);

// A CLI11 app set up the way the three programs parse: the last of a repeated option wins,
// unknown options are reported by parse() rather than by CLI11.
void configure(CLI::App& app);

// An integer option checked by parse_int; the target keeps its value (shown as the default in
// --help) unless the flag is given.
template <class T>
CLI::Option* add_int(CLI::App& app, const std::string& name, T& target, int64_t lo, int64_t hi,
                     const std::string& help) {
  return app
      .add_option_function<std::string>(
          name,
          [&target, name, lo, hi](const std::string& v) { target = T(parse_int(name, v, lo, hi)); },
          help)
      ->type_name("INT")
      ->default_str(std::to_string(target));
}

// An option `--name V` whose value is converted by `convert(name, V)` (parse_size, ...).
template <class T, class Convert>
CLI::Option* add_converted(CLI::App& app, const std::string& name, T& target, Convert convert,
                           const std::string& help) {
  return app.add_option_function<std::string>(
      name, [&target, name, convert](const std::string& v) { target = convert(name, v); }, help);
}

// Parses the arguments after the program name (argv[1..]). Returns false when --help was asked
// for (the help is printed to stdout); throws InvalidInput for an unknown option, a missing or
// malformed value, a stray argument or a missing required option.
bool parse(CLI::App& app, const std::vector<std::string>& args);
bool parse(CLI::App& app, int argc, const char* const* argv);

}  // namespace stipple::flags
