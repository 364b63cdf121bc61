// Fixture: io calling sim, and CLI11 in the library.
#include "psmc/io/paths.hpp"
#include "psmc/sim/simulation.hpp"
#include <CLI/CLI.hpp>
#include <urdf_parser/urdf_parser.h>
