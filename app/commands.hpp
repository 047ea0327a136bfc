#pragma once
// Subcommands of the slidelink executable, grouped by the library they need.

#include <CLI/CLI.hpp>

namespace slidelink::app {

// Exit statuses shared by every command.
enum Exit : int { ok = 0, io_error = 1, bad_input = 2, numerical_failure = 3 };

void register_core_commands(CLI::App& app, int& exit_code);    // run, info
void register_render_commands(CLI::App& app, int& exit_code);  // render, plot, contact-sheet
void register_converge_commands(CLI::App& app, int& exit_code);  // converge, estimate; + cvode_* integrators when built

}  // namespace slidelink::app
