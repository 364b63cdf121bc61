// Fixture: analysis calling the experiments above it.
#include "psmc/analysis/metrics.hpp"
#include "psmc/experiments/scenario.hpp"
