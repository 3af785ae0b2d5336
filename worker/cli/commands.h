#pragma once
// The subcommands of `stipple`. Each takes the arguments after its name and returns the exit code:
// 0 success, 2 bad input (one line on stderr naming the file and the problem), 1 our fault.
// Errors are thrown as the typed errors of errors/errors.h; main() maps them to exit codes.
#include <string>
#include <vector>

namespace stipple::cli {

using Args = std::vector<std::string>;

int run_build(const Args& args);    // build_command.cpp
int run_info(const Args& args);     // info_command.cpp
int run_export(const Args& args);   // export_command.cpp
int run_render(const Args& args);   // render_command.cpp
int run_measure(const Args& args);  // measure_command.cpp
int run_tiles(const Args& args);    // tiles_command.cpp
int run_refine(const Args& args);   // refine_command.cpp

}  // namespace stipple::cli
