// Controller parameters: parse_controller_params on compact4, then configure a controller.
#include "fuzz_common.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/io/controller_params.hpp"
#include "psmc/io/robot_files.hpp"
#include "psmc/analysis/gain_design.hpp"

PSMC_FUZZ_TARGET(fuzz_params) {
  static const psmc::Model model = psmc::io::load_default_robot();
  return psmc::fuzz::guarded([&] {
    const psmc::io::YamlCursor root = psmc::io::load_yaml_string(psmc::fuzz::text(data, size), "fuzz.yaml");
    const psmc::ControllerParams p = psmc::io::parse_controller_params(root, model, psmc::default_params(model));
    auto c = psmc::make_controller(model, p);
    psmc::Sensors s(model.k);
    psmc::Reference r(model.k);
    psmc::Command out(model.k);
    c->reset(s);
    if (!psmc::continuous_form(*c)) c->update(0.0, c->period(), s, r, out);
  });
}
