// psmc: command-line front end. Thin: parses arguments and calls the library.
// Exit status: 0 success, 2 bad input (message on stderr), 1 internal failure.
#include <iostream>

#include "commands.hpp"
#include "psmc/errors.hpp"

int main(int argc, char** argv) {
  CLI::App app{"psmc: Proxy-based Sliding Mode Control for compliant-joint arms (Kashiri et al. 2014)"};
  app.require_subcommand(1);
  psmc::cli::add_dynamics_command(app);
  psmc::cli::add_lq_command(app);
  psmc::cli::add_run_command(app);
  psmc::cli::add_paper_command(app);
  psmc::cli::add_analyze_command(app);
  psmc::cli::add_export_mjcf_command(app);
  psmc::cli::add_tune_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const psmc::Error& e) {
    std::cerr << "psmc: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "psmc: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
