// psmc: command-line front end. Thin: parses arguments and calls the library.
// Exit status (docs/errors.md): 0 success; 1 internal failure; 2 bad input (message on stderr);
// 3 an unstable loop refused by the guard before a run; 4 a run that faulted or diverged;
// 128 + N a run or batch stopped by signal N (130 SIGINT, 143 SIGTERM).
#include <iostream>

#include "commands.hpp"
#include "psmc/errors.hpp"

int main(int argc, char** argv) {
  CLI::App app{"psmc: Proxy-based Sliding Mode Control for compliant-joint arms (Kashiri et al. 2014)"};
  app.footer(
      "Exit status (docs/errors.md):\n"
      "  0        success\n"
      "  1        internal error (a bug: please report the command line)\n"
      "  2        bad input: a file, a key or an option (the message names it)\n"
      "  3        run, paper: the closed loop is unstable at an operating point of the scenario;\n"
      "           refused before the run (--allow-unstable runs it anyway)\n"
      "  4        run, paper: a run faulted or diverged; its results are written with \"status\"\n"
      "           in metrics.json (--allow-faults exits 0)\n"
      "  130, 143 run, paper: stopped by SIGINT / SIGTERM (128 + signal) at a sample boundary;\n"
      "           the interrupted run's files are not written");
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
  } catch (const psmc::cli::ExitStatus& e) {
    std::cerr << "psmc: " << e.message << "\n";
    return e.status;
  } catch (const psmc::UnstableLoopError& e) {
    std::cerr << "psmc: refused: " << e.what() << "\n";
    return psmc::cli::kExitUnstable;
  } catch (const psmc::Error& e) {
    std::cerr << "psmc: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "psmc: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
