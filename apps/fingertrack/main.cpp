// fingertrack: finger tracking from five fingertip markers and a rigid body.
#include <iostream>

#include "commands.h"
#include "fingertrack/core/error.h"

int main(int argc, char** argv) {
  CLI::App app{
      "fingertrack: tracks all fingers of a hand from five fingertip markers and a rigid body on the back "
      "of the hand.\nRun 'fingertrack <command> --help' for the options of a command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "fingertrack 0.1.0");
  ft::cli::Runner run;
  ft::cli::add_synth(app, run);
  ft::cli::add_info(app, run);
  ft::cli::add_render(app, run);
  ft::cli::add_stats(app, run);
  ft::cli::add_train(app, run);
  ft::cli::add_eval(app, run);
  ft::cli::add_sweep(app, run);
  ft::cli::add_label(app, run);
  ft::cli::add_solve(app, run);
  ft::cli::add_calibrate(app, run);
  ft::cli::add_adapt(app, run);
  ft::cli::add_perturb(app, run);
  ft::cli::add_replay(app, run);
  ft::cli::add_serve(app, run);
  ft::cli::add_discover(app, run);
  app.footer(
      "Exit status: 0 done; 1 failed while running (a port taken, no NatNet server answered, a write failed); "
      "2 bad input (the command line, or a file, model, calibration or configuration that cannot be used: the message "
      "names it, with the line, byte or key); 130/143 stopped by a second Ctrl-C/SIGTERM.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help, the version or the usage error
    return rc == 0 ? 0 : 2;
  }
  try {
    return run();
  } catch (const ft::FormatError& e) {
    std::cerr << "fingertrack: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    // Values that cannot be used: a missing rigid body, an unknown side, a bad address.
    std::cerr << "fingertrack: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "fingertrack: " << e.what() << "\n";
    return 1;
  }
}
