#include "psmc/io/controller_params.hpp"

#include <cmath>
#include <cstdio>

namespace psmc::io {

const std::vector<std::string>& controller_param_keys() {
  static const std::vector<std::string> keys = {"kind", "form", "T", "K_P", "K_I", "K_D", "Gamma", "lambda",
                                                "D_a", "lq", "qbar", "max_speed", "range_margin",
                                                "oscillation", "torque_loop", "K_T"};
  return keys;
}

ControllerParams parse_controller_params(const YamlCursor& node, const Model& model, ControllerParams p) {
  node.only_keys(controller_param_keys());
  const int k = model.k;
  if (node.has("kind")) {
    const std::string kind = node["kind"].as_string();
    if (kind == "psmc") p.kind = ControllerParams::Kind::psmc;
    else if (kind == "pd") p.kind = ControllerParams::Kind::pd;
    else if (kind == "tomei") p.kind = ControllerParams::Kind::tomei;
    else node["kind"].fail("expected psmc, pd or tomei, got '" + kind + "'");
  }
  if (node.has("form")) {
    const std::string form = node["form"].as_string();
    if (form == "discrete") p.form = ControllerParams::Form::discrete;
    else if (form == "continuous") p.form = ControllerParams::Form::continuous;
    else node["form"].fail("expected discrete or continuous, got '" + form + "'");
  }
  if (node.has("torque_loop")) {
    const std::string loop = node["torque_loop"].as_string();
    if (loop == "fl_lq") p.torque_loop = ControllerParams::TorqueLoop::fl_lq;
    else if (loop == "passive") p.torque_loop = ControllerParams::TorqueLoop::passive;
    else node["torque_loop"].fail("expected fl_lq or passive, got '" + loop + "'");
  }
  if (node.has("T")) p.T = node["T"].as_double();
  // per-joint vectors: one value for all joints, or k values
  for (auto [key, v] : {std::pair{"K_P", &p.K_P}, {"K_I", &p.K_I}, {"K_D", &p.K_D}, {"Gamma", &p.Gamma},
                        {"lambda", &p.lambda}, {"D_a", &p.D_a}, {"K_T", &p.K_T}})
    if (node.has(key)) *v = node[key].as_vector(k);
  if (node.has("lq")) {
    const YamlCursor lq = node["lq"];
    lq.only_keys({"q_phi", "q_dphi", "q_tauI", "r", "mu"});
    for (auto [key, v] : {std::pair{"q_phi", &p.lq.q_phi}, {"q_dphi", &p.lq.q_dphi}, {"q_tauI", &p.lq.q_tauI},
                          {"r", &p.lq.r}, {"mu", &p.lq.mu}})
      if (lq.has(key)) *v = lq[key].as_double();
  }
  if (node.has("qbar")) {
    const YamlCursor qb = node["qbar"];
    qb.only_keys({"tolerance", "residual_tolerance", "r_max"});
    if (qb.has("tolerance")) p.qbar.tolerance = qb["tolerance"].as_double();
    if (qb.has("residual_tolerance")) p.qbar.residual_tolerance = qb["residual_tolerance"].as_double();
    if (qb.has("r_max")) p.qbar.r_max = qb["r_max"].as_int();
  }
  if (node.has("max_speed")) p.max_speed = node["max_speed"].as_double();
  if (node.has("range_margin")) p.range_margin = node["range_margin"].as_double();
  if (node.has("oscillation")) {
    const YamlCursor osc = node["oscillation"];
    osc.only_keys({"amplitude", "samples"});
    if (osc.has("amplitude")) p.oscillation.amplitude = osc["amplitude"].as_double();
    if (osc.has("samples")) p.oscillation.samples = osc["samples"].as_int();
  }
  // the rules are validate_params' (control); its errors name the YAML key: add the file and the
  // node's path (the mapping itself for a key it does not have, e.g. K_A)
  try {
    validate_params(model, p);
  } catch (const InputError& e) {
    YamlCursor at = node.has(e.key) ? node[e.key] : node;
    at.fail(e.message);
  }
  return p;
}

double peek_sample_period(const YamlCursor* node) {
  if (node) node->require_map();
  if (!node || !node->has("T")) return ControllerParams{}.T;
  const double T = (*node)["T"].as_double();
  // the rule of ControllerParams::T, named at the key
  try {
    validate_sample_period(T);
  } catch (const InputError& e) {
    (*node)["T"].fail(e.message);
  }
  return T;
}

namespace {

// A double that reads back exactly (".inf" for +∞, YAML's spelling).
std::string yaml_number(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string yaml_vector(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + yaml_number(v[i]);
  return s + "]";
}

}  // namespace

std::string controller_params_yaml(const ControllerParams& p, const std::vector<std::string>& comment) {
  std::string s;
  for (const std::string& c : comment) s += "# " + c + "\n";
  const char* kind = p.kind == ControllerParams::Kind::psmc ? "psmc" : p.kind == ControllerParams::Kind::pd ? "pd" : "tomei";
  s += "controller:\n";
  s += std::string("  kind: ") + kind + "\n";
  s += std::string("  form: ") + (p.form == ControllerParams::Form::discrete ? "discrete" : "continuous") + "\n";
  if (p.torque_loop == ControllerParams::TorqueLoop::passive) s += "  torque_loop: passive\n";
  s += "  T: " + yaml_number(p.T) + "\n";
  for (auto [key, v] : {std::pair{"K_P", &p.K_P}, {"K_I", &p.K_I}, {"K_D", &p.K_D}, {"Gamma", &p.Gamma},
                        {"lambda", &p.lambda}, {"D_a", &p.D_a}})
    s += std::string("  ") + key + ": " + yaml_vector(*v) + "\n";
  if (p.K_T.size()) s += "  K_T: " + yaml_vector(p.K_T) + "\n";
  s += "  lq: {q_phi: " + yaml_number(p.lq.q_phi) + ", q_dphi: " + yaml_number(p.lq.q_dphi) +
       ", q_tauI: " + yaml_number(p.lq.q_tauI) + ", r: " + yaml_number(p.lq.r) + ", mu: " + yaml_number(p.lq.mu) + "}\n";
  s += "  qbar: {tolerance: " + yaml_number(p.qbar.tolerance) + ", residual_tolerance: " +
       yaml_number(p.qbar.residual_tolerance) + ", r_max: " + std::to_string(p.qbar.r_max) + "}\n";
  s += "  max_speed: " + yaml_number(p.max_speed) + "\n";
  s += "  range_margin: " + yaml_number(p.range_margin) + "\n";
  return s;
}

}  // namespace psmc::io
