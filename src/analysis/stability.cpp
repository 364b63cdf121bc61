// Small-signal stability of the sampled and the continuous-time closed loop by numerical
// linearisation (the maths is in include/psmc/analysis/stability.hpp and docs/stability.md).
#include "psmc/analysis/stability.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>

#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"

namespace psmc {

namespace {

// q1…qk theta1… dq1… dtheta1… with an optional suffix.
void plant_names(int k, const std::string& suffix, std::vector<std::string>& out) {
  for (const char* base : {"q", "theta", "dq", "dtheta"})
    for (int i = 1; i <= k; ++i) out.push_back(base + std::to_string(i) + suffix);
}

// Names of a controller state of size n: the cascade layout [a; ȧ; τ̃_I; ∫e] when n = 4k.
void controller_names(int k, int n, std::vector<std::string>& out) {
  if (n == 4 * k) {
    for (const char* base : {"a", "da", "tauI", "inte"})
      for (int i = 1; i <= k; ++i) out.push_back(base + std::to_string(i));
  } else {
    for (int i = 1; i <= n; ++i) out.push_back("c" + std::to_string(i));
  }
}

// Fault bits as 0x… text.
std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%x", v);
  return buf;
}

// ‖·‖∞ that also works for an empty vector.
double inf_norm(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>(); }

// Name of the largest component of an eigenvector of the restricted matrix.
std::string dominant(const Eigen::VectorXcd& v, const std::vector<std::string>& names) {
  Eigen::Index i = 0;
  v.cwiseAbs().maxCoeff(&i);
  return static_cast<std::size_t>(i) < names.size() ? names[static_cast<std::size_t>(i)] : "";
}

// Eigen-decomposition of A; one Mode per eigenvalue with Im ≥ 0 (conjugates dropped), s from `to_s`.
template <class ToS>
std::vector<Mode> modes_of(const Eigen::MatrixXd& A, const std::vector<std::string>& names, bool sampled, ToS to_s) {
  std::vector<Mode> modes;
  if (A.rows() == 0) return modes;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, true);
  if (es.info() != Eigen::Success) throw Error("stability: the eigenvalue solver did not converge");
  const Eigen::VectorXcd& ev = es.eigenvalues();
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    const std::complex<double> z = ev[i];
    if (z.imag() < 0.0) continue;
    Mode m;
    m.z = z;
    m.magnitude = std::abs(z);
    if (sampled && m.magnitude == 0.0) {
      // a dead-beat mode: s = −∞
      m.s = {-std::numeric_limits<double>::infinity(), 0.0};
      m.natural_frequency = std::numeric_limits<double>::infinity();
      m.damping_ratio = 1.0;
    } else {
      m.s = to_s(z);
      m.natural_frequency = std::abs(m.s);
      m.damping_ratio = m.natural_frequency > 0.0 ? -m.s.real() / m.natural_frequency : 0.0;
    }
    m.dominant_state = dominant(es.eigenvectors().col(i), names);
    modes.push_back(m);
  }
  return modes;
}

// Restriction of A and of the names to the kept indices.
Eigen::MatrixXd restrict(const Eigen::MatrixXd& A, const std::vector<int>& kept) {
  const auto n = static_cast<Eigen::Index>(kept.size());
  Eigen::MatrixXd R(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) R(i, j) = A(kept[static_cast<std::size_t>(i)], kept[static_cast<std::size_t>(j)]);
  return R;
}

std::vector<std::string> restrict(const std::vector<std::string>& names, const std::vector<int>& kept) {
  std::vector<std::string> out;
  for (int i : kept) out.push_back(names[static_cast<std::size_t>(i)]);
  return out;
}

ControllerParams with_form(ControllerParams p, ControllerParams::Form form) {
  p.form = form;
  return p;
}

// Gauss–Newton on the last nc entries of y so that g(y) = 0 (g = Φ(y) − y or f(y)); the first
// entries (the plant state) stay. Minimum-norm steps, since decoupled states make ∂g/∂c singular.
Eigen::VectorXd equilibrate_controller(const VectorMap& g, Eigen::VectorXd y, int nc, double step) {
  if (nc == 0) return y;
  Eigen::VectorXd r;
  for (int it = 0; it < 8; ++it) {
    g(y, r);
    if (inf_norm(r) < 1e-13) break;
    const Eigen::MatrixXd J = central_jacobian(g, y, step).rightCols(nc);
    const Eigen::VectorXd dc = J.completeOrthogonalDecomposition().solve(r);
    y.tail(nc) -= dc;
    if (inf_norm(dc) < 1e-15 * std::max(1.0, inf_norm(y.tail(nc)))) break;
  }
  return y;
}

// Equilibrium, Jacobian, decoupled split and modes of one loop into rep (not the verdict).
// f: the loop map; g: its fixed-point residual; nc: size of the controller state (last entries).
template <class Modes>
void linearise(const VectorMap& f, const VectorMap& g, const Eigen::VectorXd& y_reset, int nc,
               const std::vector<std::string>& names, const StabilityOptions& opt, LoopLinearisation& rep,
               Modes modes) {
  Eigen::VectorXd r;
  g(y_reset, r);
  rep.reset_residual = inf_norm(r);
  rep.y0 = opt.equilibrate ? equilibrate_controller(g, y_reset, nc, opt.step) : y_reset;
  g(rep.y0, r);
  rep.equilibrium_residual = inf_norm(r);
  rep.state_names = names;
  rep.jacobian = central_jacobian(f, rep.y0, opt.step);
  if (opt.drop_decoupled) {
    rep.kept = split_decoupled(rep.jacobian, names, rep.decoupled);
  } else {
    rep.kept.resize(names.size());
    for (std::size_t i = 0; i < names.size(); ++i) rep.kept[i] = static_cast<int>(i);
  }
  rep.modes = modes(restrict(rep.jacobian, rep.kept), restrict(names, rep.kept));
}

}  // namespace

Model small_signal_model(Model model) {
  model.tau_m_max.resize(0);
  model.dtheta_max.resize(0);
  model.dtheta_knee.resize(0);
  return model;
}

// ---- the sampled loop ---------------------------------------------------------------------

SampledLoopMap::SampledLoopMap(const Model& model, const ControllerParams& params, const ReferenceTrajectory& ref,
                               const SimOptions& sim, const VecRef& x0)
    : model_(small_signal_model(model)),
      controller_(make_controller(model_, with_form(params, ControllerParams::Form::discrete))),
      state_(discrete_state(*controller_)),
      plant_(make_plant(model_, sim.plant)),
      T_(params.T),
      delay_(sim.sensors.delay),
      nc_(0),
      io_(model.k) {
  const int k = model.k;
  if (x0.size() != 4 * k) throw InputError("", "initial", "state must have 4k = " + std::to_string(4 * k) + " entries");
  if (ref.k() != k) throw InputError("", "reference", "expected " + std::to_string(k) + " joint references");
  // the reference of sample 0, held
  ref.at_sample(0, T_, io_.r);
  nc_ = state_ ? state_->discrete_state_size() : 0;
  x_ = x0;
  c_ = Eigen::VectorXd::Zero(nc_);
  // y0 = [x0; (x0); c_reset]
  const int nx = delay_ ? 8 * k : 4 * k;
  y0_.resize(nx + nc_);
  y0_.head(4 * k) = x0;
  if (delay_) y0_.segment(4 * k, 4 * k) = x0;
  SensorModel::ideal(x0, io_.s);
  controller_->reset(io_.s);
  if (state_) state_->get_discrete_state(c_);
  y0_.tail(nc_) = c_;
  plant_names(k, "", names_);
  if (delay_) plant_names(k, "_prev", names_);
  controller_names(k, nc_, names_);
}

std::uint32_t SampledLoopMap::map(const VecRef& y, Eigen::VectorXd& y_next) {
  const int k = model_.k;
  const int nx = delay_ ? 8 * k : 4 * k;
  y_next.resize(y.size());
  const std::uint32_t faults = control(y, io_.cmd.tau_m, c_);
  // x_{n+1}: the plant over one period with τ_m(n) held
  x_ = y.head(4 * k);
  hold_sample(*plant_, 0.0, T_, io_, x_);
  y_next.head(4 * k) = x_;
  if (delay_) y_next.segment(4 * k, 4 * k) = y.head(4 * k);
  y_next.segment(nx, nc_) = c_;
  return faults;
}

std::uint32_t SampledLoopMap::control(const VecRef& y, Eigen::VectorXd& tau_m, Eigen::VectorXd& c_next) {
  const int k = model_.k;
  // sensors read x_n (or x_{n−1} with the delay); a fresh reset, then the state c_{n−1}
  SensorModel::ideal(delay_ ? y.segment(4 * k, 4 * k) : y.head(4 * k), io_.s);
  controller_->reset(io_.s);
  if (state_) state_->set_discrete_state(y.tail(nc_));
  control_sample(*controller_, 0.0, T_, io_);
  c_next.resize(nc_);
  if (state_) state_->get_discrete_state(c_next);
  if (&tau_m != &io_.cmd.tau_m) tau_m = io_.cmd.tau_m;
  return controller_->faults();
}

void SampledLoopMap::advance(const VecRef& x, const VecRef& tau_m, Eigen::VectorXd& x_next) {
  x_next = x;
  plant_->advance(0.0, T_, tau_m, x_next);
}

void SampledLoopMap::set_external_torque(ExternalTorque f) { plant_->set_external_torque(std::move(f)); }

void SampledLoopMap::hold_reference(const VecRef& q_d, const VecRef& dq_d) {
  if (q_d.size() != model_.k || dq_d.size() != model_.k)
    throw InputError("", "reference", "expected " + std::to_string(model_.k) + " joint references");
  io_.r.q_d = q_d;
  io_.r.dq_d = dq_d;
}

// ---- the continuous-time loop -------------------------------------------------------------

ContinuousLoopField::ContinuousLoopField(const Model& model, const ControllerParams& params,
                                         const ReferenceTrajectory& ref, const SimOptions& sim, const VecRef& x0)
    : model_(small_signal_model(model)),
      controller_(make_controller(model_, with_form(params, ControllerParams::Form::continuous))),
      form_(continuous_form(*controller_)),
      plant_(make_plant(model_, sim.plant)),
      nz_(0),
      io_(model.k) {
  const int k = model.k;
  if (x0.size() != 4 * k) throw InputError("", "initial", "state must have 4k = " + std::to_string(4 * k) + " entries");
  if (ref.k() != k) throw InputError("", "reference", "expected " + std::to_string(k) + " joint references");
  // the reference at t = 0, held
  ref.evaluate(0, 0.0, params.T, io_.r);
  if (!form_) throw Error("ContinuousLoopField: the controller has no continuous form");
  nz_ = form_->state_size();
  y0_.resize(4 * k + nz_);
  y0_.head(4 * k) = x0;
  // the controller's start values at x0 (its bumpless τ̃_I), as in a run
  SensorModel::ideal(x0, io_.s);
  controller_->reset(io_.s);
  form_->initial_state(y0_.tail(nz_));
  plant_names(k, "", names_);
  controller_names(k, nz_, names_);
}

std::uint32_t ContinuousLoopField::rhs(const VecRef& y, Eigen::VectorXd& dy) {
  const int k = model_.k;
  dy.resize(y.size());
  // a fresh reset so that q̄ is solved from a cold start at θ, then the loop's field
  SensorModel::ideal(y.head(4 * k), io_.s);
  controller_->reset(io_.s);
  loop_field(*form_, *plant_, 0.0, y, io_, dy);
  return controller_->faults();
}

// ---- numerical tools ----------------------------------------------------------------------

Eigen::MatrixXd central_jacobian(const VectorMap& f, const VecRef& y0, double step) {
  if (!(step > 0.0) || !std::isfinite(step)) throw InputError("", "step", "the finite-difference step must be > 0");
  Eigen::VectorXd base;
  f(y0, base);
  const Eigen::Index n = y0.size();
  Eigen::MatrixXd J(base.size(), n);
  Eigen::VectorXd y = y0, fp, fm;
  for (Eigen::Index j = 0; j < n; ++j) {
    // h_j = step · max(1, |y0_j|)
    const double h = step * std::max(1.0, std::abs(y0[j]));
    y[j] = y0[j] + h;
    f(y, fp);
    y[j] = y0[j] - h;
    f(y, fm);
    y[j] = y0[j];
    J.col(j) = (fp - fm) / (2.0 * h);
  }
  return J;
}

std::vector<int> split_decoupled(const Eigen::MatrixXd& A, const std::vector<std::string>& names,
                                 std::vector<DecoupledState>& decoupled) {
  std::vector<int> kept;
  for (Eigen::Index i = 0; i < A.cols(); ++i) kept.push_back(static_cast<int>(i));
  const double tol = 1e-14 * (A.size() ? A.cwiseAbs().maxCoeff() : 0.0);
  // repeat until no kept column has off-diagonal entries (within the kept set) above tol
  for (bool removed = true; removed;) {
    removed = false;
    for (std::size_t c = 0; c < kept.size(); ++c) {
      const int j = kept[c];
      double off = 0.0;
      for (int i : kept)
        if (i != j) off = std::max(off, std::abs(A(i, j)));
      if (off <= tol) {
        decoupled.push_back({names[static_cast<std::size_t>(j)], A(j, j)});
        kept.erase(kept.begin() + static_cast<std::ptrdiff_t>(c));
        removed = true;
        break;
      }
    }
  }
  return kept;
}

std::vector<Mode> sampled_modes(const Eigen::MatrixXd& A, double T, const std::vector<std::string>& names) {
  // s = ln(z) / T, principal branch
  auto modes = modes_of(A, names, true, [T](std::complex<double> z) { return std::log(z) / T; });
  std::stable_sort(modes.begin(), modes.end(), [](const Mode& a, const Mode& b) { return a.magnitude > b.magnitude; });
  return modes;
}

double sampled_spectral_radius(const Eigen::MatrixXd& A) {
  if (A.rows() == 0) return 0.0;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  if (es.info() != Eigen::Success) throw Error("stability: the eigenvalue solver did not converge");
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

std::vector<Mode> continuous_modes(const Eigen::MatrixXd& A, const std::vector<std::string>& names) {
  auto modes = modes_of(A, names, false, [](std::complex<double> s) { return s; });
  std::stable_sort(modes.begin(), modes.end(), [](const Mode& a, const Mode& b) { return a.z.real() > b.z.real(); });
  return modes;
}

std::vector<Mode> least_damped(const std::vector<Mode>& modes, std::size_t count) {
  std::vector<Mode> out = modes;
  std::stable_sort(out.begin(), out.end(), [](const Mode& a, const Mode& b) {
    if (a.damping_ratio != b.damping_ratio) return a.damping_ratio < b.damping_ratio;
    return a.magnitude > b.magnitude;
  });
  if (out.size() > count) out.resize(count);
  return out;
}

// ---- the analysis -------------------------------------------------------------------------

namespace {

// Φ of `phi` linearised about its initial(): modes, ρ(A_d), the verdict; fault bits to `faults`.
SampledLoopReport linearise_map(SampledLoopMap& phi, double T, const StabilityOptions& opt, std::uint32_t& faults) {
  SampledLoopReport rep;
  faults = 0;
  const VectorMap f_d = [&](const VecRef& y, Eigen::VectorXd& out) { faults |= phi.map(y, out); };
  const VectorMap g_d = [&](const VecRef& y, Eigen::VectorXd& out) {
    faults |= phi.map(y, out);
    out -= y;
  };
  rep.T = T;
  linearise(f_d, g_d, phi.initial(), phi.controller_state_size(), phi.state_names(), opt, rep,
            [&](const Eigen::MatrixXd& A, const std::vector<std::string>& n) { return sampled_modes(A, T, n); });
  for (const Mode& m : rep.modes) rep.spectral_radius = std::max(rep.spectral_radius, m.magnitude);
  rep.stable = rep.spectral_radius < 1.0;
  return rep;
}

}  // namespace

SampledLoopReport linearise_sampled_loop(const Model& model, const ControllerParams& params,
                                         const ReferenceTrajectory& ref, const SimOptions& sim, const VecRef& x0,
                                         const StabilityOptions& opt, std::uint32_t& faults,
                                         std::string* controller_name) {
  SampledLoopMap phi(model, params, ref, sim, x0);
  if (controller_name) *controller_name = phi.controller().name();
  return linearise_map(phi, params.T, opt, faults);
}

void linearise_continuous_loop(const Model& model, ContinuousLoopField& field, const StabilityOptions& opt,
                               std::uint32_t& faults, ContinuousLoopReport& rep) {
  rep.available = true;
  faults = 0;
  const VectorMap f_c = [&](const VecRef& y, Eigen::VectorXd& out) { faults |= field.rhs(y, out); };
  linearise(f_c, f_c, field.initial(), field.size() - 4 * model.k, field.state_names(), opt, rep,
            [](const Eigen::MatrixXd& A, const std::vector<std::string>& n) { return continuous_modes(A, n); });
  rep.max_real_part = -std::numeric_limits<double>::infinity();
  for (const Mode& m : rep.modes) rep.max_real_part = std::max(rep.max_real_part, m.z.real());
  rep.stable = rep.max_real_part < 0.0;
}

void validate_joint_clamp(const JointClamp& c) {
  if (!std::isfinite(c.stiffness) || c.stiffness <= 0.0)
    throw InputError("", "clamp", "stiffness must be a finite number > 0 [N m/rad], got " + std::to_string(c.stiffness));
  if (!std::isfinite(c.damping_ratio) || c.damping_ratio <= 0.0)
    throw InputError("", "clamp", "damping ratio must be a finite number > 0, got " + std::to_string(c.damping_ratio));
}

int clamped_substeps(const Model& model, const VecRef& q_c, double T, const JointClamp& clamp, int plant_substeps) {
  Data d(model);
  crba(model, d, q_c);
  const Eigen::MatrixXd Minv = d.M.selfadjointView<Eigen::Lower>().llt().solve(Eigen::MatrixXd::Identity(model.k, model.k));
  // the clamp's fastest mode, √(K_c max (M⁻¹)_ii), resolved like the plant's own
  const double w = std::sqrt(clamp.stiffness * Minv.diagonal().maxCoeff());
  const double n = std::ceil(w * T / kRk4MaxFrequencyStep);
  return std::max(plant_substeps, n > 1e6 ? 1000000 : static_cast<int>(n));
}

SampledLoopReport analyze_clamped_loop(const Model& model, const ControllerParams& params, const SimOptions& sim,
                                       const VecRef& x0, const JointClamp& clamp, const StabilityOptions& opt) {
  validate_joint_clamp(clamp);
  const int k = model.k;
  if (x0.size() != 4 * k) throw InputError("", "initial", "state must have 4k = " + std::to_string(4 * k) + " entries");
  const Eigen::VectorXd q_c = x0.head(k);
  // D_c,i = 2 ζ_c √(K_c M_ii(q_c))
  Data d(model);
  crba(model, d, q_c);
  const Eigen::VectorXd D_c = (2.0 * clamp.damping_ratio) * (clamp.stiffness * d.M.diagonal().array()).sqrt().matrix();
  SimOptions s = sim;
  s.plant.integrator.method = Integrator::rk4;
  s.plant.integrator.substeps =
      clamped_substeps(model, q_c, params.T, clamp, resolve_integrator(model, params.T, sim.plant.integrator).substeps);
  SampledLoopMap phi(model, params, ReferenceTrajectory::held(q_c), s, x0);
  // τ_ext = −K_c (q − q_c) − D_c q̇
  const double K_c = clamp.stiffness;
  phi.set_external_torque([q_c, D_c, K_c, k](double, const VecRef& x, VecMut tau) {
    tau = -K_c * (x.head(k) - q_c) - D_c.cwiseProduct(x.segment(2 * k, k));
  });
  std::uint32_t faults = 0;
  SampledLoopReport rep = linearise_map(phi, params.T, opt, faults);
  if (faults != 0)
    throw Error("stability: the controller faulted (bits " + hex(faults) +
                ") while the clamped loop was linearised; the initial state is not a valid operating point");
  return rep;
}

SampledLoopReport analyze_sampled_loop(const Model& model, const ControllerParams& params,
                                       const ReferenceTrajectory& ref, const SimOptions& sim, const VecRef& x0,
                                       const StabilityOptions& opt) {
  std::uint32_t faults = 0;
  SampledLoopReport rep = linearise_sampled_loop(model, params, ref, sim, x0, opt, faults);
  if (faults != 0)
    throw Error("stability: the controller faulted (bits " + hex(faults) +
                ") while the sampled loop was linearised; the initial state is not a valid operating point");
  return rep;
}

StabilityReport analyze_stability(const Model& model, const ControllerParams& params, const ReferenceTrajectory& ref,
                                  const SimOptions& sim, const VecRef& x0, const StabilityOptions& opt) {
  StabilityReport rep;
  rep.k = model.k;
  const SensorParams& sp = sim.sensors;
  if (sp.motor_counts_per_rev != 0.0 || sp.link_counts_per_rev != 0.0)
    rep.notes.push_back("encoder quantisation is not linearisable and was ignored");
  if (sp.motor_velocity_noise != 0.0 || sp.link_velocity_noise != 0.0)
    rep.notes.push_back("velocity noise was ignored (the linearisation is deterministic)");
  if (sp.delay) rep.notes.push_back("the one-sample sensor delay is modelled in the sampled loop only");

  // sampled loop: y = [x; (x_prev); c]
  std::uint32_t faults = 0;
  rep.sampled = linearise_sampled_loop(model, params, ref, sim, x0, opt, faults, &rep.controller);
  if (faults != 0)
    throw Error("stability: the controller faulted (bits " + hex(faults) +
                ") while the sampled loop was linearised; the initial state is not a valid operating point");
  Reference r0(model.k);
  ref.at_sample(0, params.T, r0);
  rep.q_d = r0.q_d;
  rep.dq_d = r0.dq_d;

  // continuous-time loop: y = [x; z], same gains
  if (!opt.continuous) {
    rep.continuous.available = false;
    rep.continuous.unavailable_reason = "not requested";
    return rep;
  }
  std::unique_ptr<ContinuousLoopField> field;
  try {
    field = std::make_unique<ContinuousLoopField>(model, params, ref, sim, x0);
  } catch (const InputError& e) {
    rep.continuous.available = false;
    rep.continuous.unavailable_reason = e.what();
    return rep;
  }
  linearise_continuous_loop(model, *field, opt, faults, rep.continuous);
  if (faults != 0)
    throw Error("stability: the controller faulted (bits " + hex(faults) +
                ") while the continuous loop was linearised; the initial state is not a valid operating point");
  return rep;
}

// ---- state names ------------------------------------------------------------------------

int joint_of_state(const std::string& name, int k) {
  // the digits before an optional "_prev"
  std::string base = name;
  if (base.size() > 5 && base.compare(base.size() - 5, 5, "_prev") == 0) base.resize(base.size() - 5);
  std::size_t d = base.size();
  while (d > 0 && std::isdigit(static_cast<unsigned char>(base[d - 1]))) --d;
  if (d == base.size() || d == 0 || base.compare(0, d, "c") == 0) return 0;
  const int j = std::atoi(base.c_str() + d);
  return j >= 1 && j <= k ? j : 0;
}

}  // namespace psmc
