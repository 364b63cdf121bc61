#pragma once
// Each subcommand of the `psmc` tool lives in its own apps/cmd_*.cpp and registers itself here.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <string>

#include "psmc/model/model.hpp"

namespace psmc::cli {

/// --urdf / --actuators options shared by every command that needs a robot (default compact4).
struct RobotOptions {
  std::string urdf, actuators;
  void add_to(CLI::App& app);
  Model load() const;
};

/// Parses "v1,v2,..." into n numbers, one per joint unless per_joint is false (throws InputError
/// naming the option).
Eigen::VectorXd parse_vector(const std::string& text, int n, const std::string& option, bool per_joint = true);

void add_dynamics_command(CLI::App& app);
void add_lq_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_paper_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_export_mjcf_command(CLI::App& app);
void add_tune_command(CLI::App& app);

}  // namespace psmc::cli
