// Fixture: sim may include core, io, sim and (in a source) MuJoCo and Boost.
#include "psmc/io/paths.hpp"
#include "psmc/model/model.hpp"
#include "psmc/sim/plant.hpp"
#include <boost/numeric/odeint.hpp>
#include <mujoco/mujoco.h>
