// psmc: command-line front end. Thin: parses arguments and calls the library.
// Exit status (docs/errors.md): 0 success; 1 internal failure; 2 bad input (message on stderr);
// 3 an unstable loop refused by the guard before a run; 4 a run that faulted or diverged;
// 128 + N a run or batch stopped by signal N (130 SIGINT, 143 SIGTERM).
#include <iostream>

#include "commands.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/suggest.hpp"

namespace {

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s.append(s.empty() ? "" : ", ").append(n);
  return s;
}

// The long and short names of an app's options ("--out", "-h").
std::vector<std::string> option_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* opt : app.get_options()) {
    for (const std::string& n : opt->get_lnames()) names.push_back("--" + n);
    for (const std::string& n : opt->get_snames()) names.push_back("-" + n);
  }
  return names;
}

// For a parse error caused by a mistyped subcommand or option: "unknown subcommand 'rn', did
// you mean 'run'?", or the valid names when none is close (docs/errors.md, section 1); "" when
// the error is about something else (a missing value, a second positional, …).
std::string unknown_name_message(CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) names.push_back(sub->get_name());
  const std::vector<CLI::App*> used = app.get_subcommands();
  CLI::App* cur = used.empty() ? &app : used.front();
  // what the subcommand in use did not take, then what was left before it
  std::vector<std::string> left = cur->remaining();
  if (left.empty() && cur != &app) {
    cur = &app;
    left = app.remaining();
  }
  if (left.empty()) return used.empty() ? "a subcommand is required: one of " + join(names) : "";
  const std::string& word = left.front();
  const std::string where = cur == &app ? "psmc" : "psmc " + cur->get_name();
  if (word.size() > 1 && word[0] == '-') {
    const std::string name = word.substr(0, word.find('='));
    const std::vector<std::string> options = option_names(*cur);
    if (const auto best = psmc::io::closest_name(name, options))
      return "unknown option '" + name + "', did you mean '" + *best + "'?";
    return "unknown option '" + name + "'; the options of '" + where + "' are: " + join(options);
  }
  if (cur != &app) return "";
  if (const auto best = psmc::io::closest_name(word, names))
    return "unknown subcommand '" + word + "', did you mean '" + *best + "'?";
  return "unknown subcommand '" + word + "'; expected one of: " + join(names);
}

}  // namespace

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
  app.set_version_flag("--version", std::string("psmc ") + PSMC_VERSION, "print the version and exit");
  psmc::cli::add_dynamics_command(app);
  psmc::cli::add_codegen_command(app);
  psmc::cli::add_lq_command(app);
  psmc::cli::add_run_command(app);
  psmc::cli::add_paper_command(app);
  psmc::cli::add_analyze_command(app);
  psmc::cli::add_export_mjcf_command(app);
  psmc::cli::add_tune_command(app);
  psmc::cli::add_plot_command(app);
  psmc::cli::add_sweep_command(app);
  psmc::cli::add_render_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // a mistyped name: say which one and what was meant (exit 2, like any usage error)
    if (dynamic_cast<const CLI::ExtrasError*>(&e) || dynamic_cast<const CLI::RequiredError*>(&e)) {
      const std::string msg = unknown_name_message(app);
      if (!msg.empty()) {
        std::cerr << "psmc: error: " << msg << "\nRun with --help for more information.\n";
        return 2;
      }
    }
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
