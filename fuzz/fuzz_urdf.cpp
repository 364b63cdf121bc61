// URDF loader: parse_urdf_chain + require_valid_model on arbitrary text.
#include "fuzz_common.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/io/robot_files.hpp"

PSMC_FUZZ_TARGET(fuzz_urdf) {
  return psmc::fuzz::guarded([&] {
    psmc::Model m = psmc::io::parse_urdf_chain(psmc::fuzz::text(data, size), "fuzz.urdf");
    // give it actuators so the full validation (incl. the uniqueness sampling) runs
    m.K_t.setConstant(m.k, 1e4);
    m.D_t.setConstant(m.k, 1.0);
    m.B.setConstant(m.k, 0.1);
    m.D_m.setConstant(m.k, 0.1);
    m.Gamma.setConstant(m.k, 10.0);
    if (m.k <= 12) psmc::require_valid_model(m, 64);
  });
}
