#pragma once
// Fixture: a public sim header including Boost (a PRIVATE dependency of psmc_sim).
#include <boost/numeric/odeint.hpp>
#include <yaml-cpp/yaml.h>
#include "psmc/io/yaml_util.hpp"
