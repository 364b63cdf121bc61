// Actuator file: parse_actuators on the compact4 chain, then validation.
#include "fuzz_common.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/io/robot_files.hpp"

PSMC_FUZZ_TARGET(fuzz_actuators) {
  static const psmc::Model chain = psmc::io::load_urdf_chain(psmc::io::default_urdf());
  return psmc::fuzz::guarded([&] {
    psmc::Model m = chain;
    psmc::io::parse_actuators(m, psmc::fuzz::text(data, size), "fuzz.yaml");
    psmc::require_valid_model(m, 64);
  });
}
