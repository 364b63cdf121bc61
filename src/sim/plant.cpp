// The plant interface (docs/method.md §1, eq. 3–5), its automatic sub-steps and the factory.
#include "psmc/sim/plant.hpp"

#include <algorithm>
#include <cmath>

#include "psmc/errors.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "psmc/sim/mujoco/mujoco_plant.hpp"

namespace psmc {

namespace {

// The model's fastest modes (64 poses, once per plant or per choice of sub-steps): the frequency
// and the rate, so the eigenvalues without the vectors.
FastestMode fastest_modes(const Model& model) { return find_fastest_mode(model, 64, false); }

int substeps_for(const FastestMode& f, double T) {
  // the stricter of the oscillation and the decay-rate bounds, at least 1; a non-finite value
  // (an invalid model) leaves the choice to validation
  const double m = std::max(std::ceil(f.frequency * T / kRk4MaxFrequencyStep), std::ceil(f.rate * T / kRk4MaxRateStep));
  if (!std::isfinite(m) || m < 1.0) return 1;
  return m > 1e6 ? 1000000 : static_cast<int>(m);
}

}  // namespace

int auto_substeps(const Model& model, double T) { return substeps_for(fastest_modes(model), T); }

IntegratorOptions resolve_integrator(const Model& model, double T, IntegratorOptions opt) {
  if (opt.substeps != 0 || !(T > 0.0) || !std::isfinite(T)) return opt;
  opt.substeps = auto_substeps(model, T);
  return opt;
}

Plant::Plant(const Model& model, const IntegratorOptions& opt)
    : model_(&model), opt_(opt),
      fastest_(opt.substeps == 0 ? fastest_modes(model) : FastestMode{}) {}

Plant::~Plant() = default;

int Plant::substeps(double T) const {
  // an explicit value is kept; 0 follows T
  return opt_.substeps > 0 ? opt_.substeps : substeps_for(fastest_, T);
}

std::unique_ptr<Plant> make_plant(const Model& model, const PlantOptions& opt) {
  // substeps 0 is "automatic" (resolve_integrator)
  if (opt.integrator.substeps < 0) throw InputError("", "substeps", "must be >= 1");
  if (opt.kind == PlantKind::own) return std::make_unique<FlexibleJointPlant>(model, opt.integrator);
  // MujocoPlant refuses any integrator but RK4 itself
  return std::make_unique<MujocoPlant>(model, opt.integrator, opt.mujoco);
}

}  // namespace psmc
