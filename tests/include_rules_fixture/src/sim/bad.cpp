// Fixture: the loop calling the analysis above it.
#include "psmc/sim/simulation.hpp"
#include "psmc/analysis/metrics.hpp"
