#pragma once
// Each subcommand of the `psmc` tool lives in its own apps/cmd_*.cpp and registers itself here.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <atomic>
#include <string>

#include "psmc/model/model.hpp"

namespace psmc::cli {

/// --urdf / --actuators options shared by every command that needs a robot (default compact4).
struct RobotOptions {
  std::string urdf, actuators;
  /// `role`: what the files do, for --help.
  void add_to(CLI::App& app, const std::string& role = "default: the built-in compact4");
  Model load() const;
};

/// Parses "v1,v2,..." into n numbers, one per joint unless per_joint is false (throws InputError
/// naming the option).
Eigen::VectorXd parse_vector(const std::string& text, int n, const std::string& option, bool per_joint = true);

/// A command's outcome other than success or bad input: main prints `psmc: MESSAGE` on stderr
/// and returns `status` (3 unstable loop refused, 4 faulted or diverged run, 128 + N signal N;
/// docs/errors.md).
struct ExitStatus {
  int status = 1;
  std::string message;
};

/// Exit statuses of the CLI (docs/errors.md, `psmc --help`).
inline constexpr int kExitUnstable = 3;  ///< the guard refused an unstable loop
inline constexpr int kExitFailedRun = 4; ///< a run faulted or diverged (without --allow-faults)

/// While alive, SIGINT and SIGTERM set a flag instead of ending the process (a second one of
/// the same kind ends it at once). One at a time.
class StopOnSignal {
 public:
  StopOnSignal();
  ~StopOnSignal();
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;
  /// The flag for SimOptions::stop / BatchOptions::stop.
  const std::atomic<bool>* flag() const;
  bool stopped() const;
  int signal_number() const;  ///< the signal that set the flag (0: none)
  /// Throws ExitStatus{128 + signal, "interrupted by SIG…: WHAT"}: if stopped() / always.
  void throw_if_stopped(const std::string& what) const;
  [[noreturn]] void throw_interrupted(const std::string& what) const;
};

void add_dynamics_command(CLI::App& app);
void add_codegen_command(CLI::App& app);
void add_lq_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_paper_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_export_mjcf_command(CLI::App& app);
void add_tune_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_render_command(CLI::App& app);

}  // namespace psmc::cli
