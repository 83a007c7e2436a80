// Subcommands of the fingertrack CLI.
#pragma once
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <functional>
#include <optional>

#include "fingertrack/core/error.h"
#include "fingertrack/io/truth.h"

namespace ft::cli {

using Runner = std::function<int()>;
/// The markers' diameter option of synth, train, adapt and calibrate (mm, 1-30; default 4, the SPEC's).
inline CLI::Option* add_marker_diameter(CLI::App* c, const std::string& name, double& mm, const std::string& help) {
  return c->add_option(name, mm, help)->check(CLI::Range(1.0, 30.0));
}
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
void add_discover(CLI::App& app, Runner& run);
void add_adapt(CLI::App& app, Runner& run);
void add_perturb(CLI::App& app, Runner& run);

/// The simulator's ground truth beside a take, for scoring: nullopt when there is none, or
/// when the one there belongs to another take or is malformed (said on stderr: never scored).
/// Without the joint angles: scoring uses the labels and the points only; without the points
/// unless with_points (a caller that reads them block by block).
inline std::optional<Truth> truth_for_scoring(const std::string& take_path, bool with_points = true) {
  if (!has_truth(take_path)) return std::nullopt;
  try {
    return read_truth(take_path, false, with_points);
  } catch (const FormatError& e) {
    std::fprintf(stderr, "fingertrack: not scored against the ground truth: %s\n", e.what());
    return std::nullopt;
  }
}

/// For the long-running commands (serve, replay): installs the SIGINT/SIGTERM handlers and
/// returns the flag they set. The first signal asks for a clean stop (report written, sockets
/// closed); a second one exits at once.
inline const std::atomic<bool>& stop_on_signals() {
  static std::atomic<bool> stop{false};
  std::signal(SIGINT, [](int) {
    if (stop.exchange(true)) std::_Exit(130);
  });
  std::signal(SIGTERM, [](int) {
    if (stop.exchange(true)) std::_Exit(143);
  });
  return stop;
}

}  // namespace ft::cli
