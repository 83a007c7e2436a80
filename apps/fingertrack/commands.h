// Subcommands of the fingertrack CLI.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>

namespace ft::cli {

using Runner = std::function<int()>;
/// Each adds its subcommand to app and sets run to what it executes when chosen.
void add_synth(CLI::App& app, Runner& run);
void add_info(CLI::App& app, Runner& run);
void add_render(CLI::App& app, Runner& run);
void add_stats(CLI::App& app, Runner& run);
void add_train(CLI::App& app, Runner& run);
void add_eval(CLI::App& app, Runner& run);
void add_sweep(CLI::App& app, Runner& run);
void add_label(CLI::App& app, Runner& run);
void add_solve(CLI::App& app, Runner& run);
void add_calibrate(CLI::App& app, Runner& run);
void add_replay(CLI::App& app, Runner& run);
void add_serve(CLI::App& app, Runner& run);

}  // namespace ft::cli
