#pragma once
// Fixture of tests/include_rules_fixture/check.sh: core including sim and MuJoCo (two violations), model/ including dynamics/ (one).
#include "psmc/sim/simulation.hpp"
#include <mujoco/mujoco.h>
#include <Eigen/Core>
#include <vector>
#include "psmc/dynamics/data.hpp"
