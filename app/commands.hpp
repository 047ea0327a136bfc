#pragma once
// Subcommands of the slidelink executable, grouped by the library they need.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "core/load.hpp"

namespace slidelink::app {

// Exit statuses shared by every command.
enum Exit : int { ok = 0, io_error = 1, bad_input = 2, numerical_failure = 3 };

// Loads a case for command `cmd`; a LoadError is printed (it names the key),
// sets `code` to bad_input and gives nothing.
inline std::optional<Model> load(const char* cmd, const std::string& path, const std::vector<std::string>& sets,
                                 int& code) {
  try {
    return load_case(path, sets);
  } catch (const LoadError& e) {
    std::fprintf(stderr, "%s: error: %s\n", cmd, e.what());
    code = bad_input;
    return std::nullopt;
  }
}

// The whole command line: parses argv, runs the command, returns its exit status.
int run_cli(int argc, char** argv);

void register_core_commands(CLI::App& app, int& exit_code);    // run, info
void register_render_commands(CLI::App& app, int& exit_code);  // render, plot, contact-sheet, figures
void register_serve_command(CLI::App& app, int& exit_code);     // serve (app/cmd_serve.cpp)
// A function of the render module by name, or null (the error printed for `cmd`).
void* draw_entry(const char* cmd, const char* name);
void register_converge_commands(CLI::App& app, int& exit_code);  // converge, estimate; + cvode_* integrators when built
void register_sweep_commands(CLI::App& app, int& exit_code);  // sweep, sweep-run, sweep-collect, plot-sweep (app/cmd_sweep.cpp)

}  // namespace slidelink::app
