// Gain design for any robot: reduced single-joint search, then verification and back-off on the
// full sampled loop over a pose set (the method is in include/psmc/analysis/gain_design.hpp and
// docs/gain_design.md).
#include "psmc/analysis/gain_design.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <limits>
#include <thread>
#include <utility>

#include "psmc/control/lq_design.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/model_check.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/sim/reference.hpp"
#include "psmc/sim/simulation.hpp"
#include "psmc/analysis/stability.hpp"

namespace psmc {

namespace {

// printf into a std::string.
template <class... A>
std::string fmt(const char* f, A... a) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a...);
  return buf;
}

// Radical inverse of i in base b (Halton sequence).
double radical_inverse(long i, int b) {
  double f = 1.0, r = 0.0;
  for (long n = i; n > 0; n /= b) {
    f /= b;
    r += f * static_cast<double>(n % b);
  }
  return r;
}

constexpr int kPrimes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89};


// Gains of params with K_P, K_D, D_a multiplied by f (λ = K_D/K_P unchanged).
ControllerParams scaled(ControllerParams p, double f) {
  p.K_P *= f;
  p.K_D *= f;
  p.D_a *= f;
  return p;
}

// The sampled loop linearised at rest at pose q with q_d = q: spectral radius and modes.
struct PoseCheck {
  double rho = 0;
  std::vector<Mode> modes;
};

// The sampled map of (model, params) with ideal sensors and the given plant integration.
SampledLoopMap make_map(const Model& model, const ControllerParams& p, const IntegratorOptions& integ) {
  SimOptions sim;
  sim.plant.integrator = integ;
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.k);
  return SampledLoopMap(model, p, ReferenceTrajectory::zero(model.k), sim, equilibrium_state(model, q));
}

// The plant half of Φ linearised at (x0, τ_m0): x_{n+1} ≈ P_x δx_n + P_u δτ_m by central
// differences with the steps of central_jacobian. It does not depend on the gains, so one serves
// every gain set and every back-off round at a pose.
struct PlantLinearisation {
  Eigen::MatrixXd P_x;  // [4k×4k]
  Eigen::MatrixXd P_u;  // [4k×k]
};

PlantLinearisation linearise_plant(SampledLoopMap& phi, const Eigen::VectorXd& x0, const Eigen::VectorXd& u0, double step) {
  PlantLinearisation L{Eigen::MatrixXd(x0.size(), x0.size()), Eigen::MatrixXd(x0.size(), u0.size())};
  Eigen::VectorXd x = x0, u = u0, fp, fm;
  // column j of the derivative against v (x or u): central difference, h = step · max(1, |v_j|)
  auto column = [&](Eigen::VectorXd& v, Eigen::Index j, auto col) {
    const double v0 = v[j], h = step * std::max(1.0, std::abs(v0));
    v[j] = v0 + h;
    phi.advance(x, u, fp);
    v[j] = v0 - h;
    phi.advance(x, u, fm);
    v[j] = v0;
    col = (fp - fm) / (2.0 * h);
  };
  for (Eigen::Index j = 0; j < x0.size(); ++j) column(x, j, L.P_x.col(j));
  for (Eigen::Index j = 0; j < u0.size(); ++j) column(u, j, L.P_u.col(j));
  return L;
}

// Φ's Jacobian at y0 by the chain rule over its two halves: the controller half (τ_m and c_n
// against every entry of y, central differences; cheap) and the plant half `plant`. It agrees with
// central_jacobian of Φ up to the truncation and round-off of central differences (ρ to 2e-6,
// docs/gain_design.md). No sensor delay: y = [x; c]. Returns the fault bits seen.
std::uint32_t chain_jacobian(SampledLoopMap& phi, const VecRef& y0, const PlantLinearisation& plant, double step,
                             Eigen::MatrixXd& J) {
  const auto n = y0.size(), nx = plant.P_x.rows(), nc = n - nx;
  Eigen::MatrixXd U(plant.P_u.cols(), n), C(nc, n);
  Eigen::VectorXd y = y0, up, um, cp, cm;
  std::uint32_t faults = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double h = step * std::max(1.0, std::abs(y0[j]));
    y[j] = y0[j] + h;
    faults |= phi.control(y, up, cp);
    y[j] = y0[j] - h;
    faults |= phi.control(y, um, cm);
    y[j] = y0[j];
    U.col(j) = (up - um) / (2.0 * h);
    C.col(j) = (cp - cm) / (2.0 * h);
  }
  J.resize(n, n);
  J.topRows(nx) = plant.P_u * U;
  J.topLeftCorner(nx, nx) += plant.P_x;
  J.bottomRows(nc) = C;
  return faults;
}

// Φ's Jacobian at the equilibrium of pose q (rest at q, q_d = q held). The controller state there
// is known in closed form: q̄ = q, τ_c = 0 (a = ȧ = 0), and eq. (31) gives τ_m = g(q) when
// B K_τI τ̃_I = −B K_φ φ, so τ̃_I = −K_φ φ / K_τI. The residual ‖Φ(y0) − y0‖∞ is checked; if
// it is not at round-off (another torque loop), analyze_stability's Gauss–Newton finds it.
// `plant` is the pose's plant linearisation (computed here when empty). Without need_modes only ρ
// is computed when it is < 1 (the margin checks: the modes serve only to blame a failure).
PoseCheck check_pose(const Model& model, SampledLoopMap& phi, const ControllerParams& p, const LqDesign& lq,
                     const Eigen::VectorXd& q, const IntegratorOptions& integ, PlantLinearisation& plant,
                     bool need_modes = true) {
  const int k = model.k;
  const Eigen::VectorXd x0 = equilibrium_state(model, q);
  phi.hold_reference(q, Eigen::VectorXd::Zero(k));
  // y0 = [x0; a = 0; ȧ = 0; τ̃_I; ∫e = 0]
  Eigen::VectorXd y0 = Eigen::VectorXd::Zero(phi.size());
  y0.head(4 * k) = x0;
  const Eigen::ArrayXd phi0 = (x0.segment(k, k) - x0.head(k)).array();
  // the passive loop has no integral (τ̃_I stays 0)
  if (p.torque_loop == ControllerParams::TorqueLoop::fl_lq)
    y0.segment(6 * k, k) = (-lq.K_phi.array() * phi0 / lq.K_tauI.array()).matrix();
  Eigen::VectorXd y1;
  std::uint32_t faults = phi.map(y0, y1);
  const double scale = std::max(1.0, y0.lpNorm<Eigen::Infinity>());
  PoseCheck out;
  if (phi.size() != 8 * k || faults != 0 || !((y1 - y0).lpNorm<Eigen::Infinity>() <= 1e-10 * scale)) {
    SimOptions sim;
    sim.plant.integrator = integ;
    StabilityOptions so;
    so.continuous = false;
    const StabilityReport r = analyze_stability(model, p, ReferenceTrajectory::held(q), sim, x0, so);
    out.rho = r.sampled.spectral_radius;
    out.modes = r.sampled.modes;
    return out;
  }
  const double step = StabilityOptions{}.step;
  if (plant.P_x.size() == 0) {
    Eigen::VectorXd u0, c0;
    phi.control(y0, u0, c0);
    plant = linearise_plant(phi, x0, u0, step);
  }
  Eigen::MatrixXd J;
  faults |= chain_jacobian(phi, y0, plant, step, J);
  if (faults != 0) throw Error("gain design: the controller faulted while the loop was linearised");
  std::vector<DecoupledState> dec;
  const std::vector<int> kept = split_decoupled(J, phi.state_names(), dec);
  const auto n = static_cast<Eigen::Index>(kept.size());
  Eigen::MatrixXd R(n, n);
  std::vector<std::string> names;
  for (Eigen::Index i = 0; i < n; ++i) {
    names.push_back(phi.state_names()[static_cast<std::size_t>(kept[static_cast<std::size_t>(i)])]);
    for (Eigen::Index jj = 0; jj < n; ++jj)
      R(i, jj) = J(kept[static_cast<std::size_t>(i)], kept[static_cast<std::size_t>(jj)]);
  }
  if (!need_modes) {
    out.rho = sampled_spectral_radius(R);
    if (out.rho < 1.0) return out;
  }
  out.modes = sampled_modes(R, p.T, names);
  out.rho = 0.0;
  for (const Mode& m : out.modes) out.rho = std::max(out.rho, m.magnitude);
  return out;
}

// The joint a mode belongs to (0-based, that of its dominant state; −1 for none).
int mode_joint(const Mode& m, int k) { return joint_of_state(m.dominant_state, k) - 1; }

// Is the mode dominant: ω_n ≤ dominance · ω_j, ω_j [k] the position bandwidth of the mode's joint
// (of the fastest joint for a mode of no joint)? Slower modes shape the response; faster ones
// only have to be stable.
bool is_dominant(const Mode& m, const std::vector<double>& omega, double dominance) {
  const int j = mode_joint(m, static_cast<int>(omega.size()));
  const double w = j >= 0 ? omega[static_cast<std::size_t>(j)] : *std::max_element(omega.begin(), omega.end());
  return m.natural_frequency <= dominance * w;
}

// Smallest ζ of the dominant modes, per joint into zeta [k] (min-updated); returns the overall min.
double dominant_damping(const std::vector<Mode>& modes, const std::vector<double>& omega, double dominance,
                        std::vector<double>& zeta) {
  double zmin = 1.0;
  for (const Mode& m : modes) {
    if (!is_dominant(m, omega, dominance)) continue;
    zmin = std::min(zmin, m.damping_ratio);
    const int j = mode_joint(m, static_cast<int>(zeta.size()));
    if (j >= 0) zeta[static_cast<std::size_t>(j)] = std::min(zeta[static_cast<std::size_t>(j)], m.damping_ratio);
  }
  return zmin;
}

// The torque loop a design is made for: eq. (31) (fl_lq), or the passive loop with gain K_T on
// every joint.
struct TorqueLoopChoice {
  ControllerParams::TorqueLoop loop = ControllerParams::TorqueLoop::fl_lq;
  double K_T = 0.0;
};

// Kind psmc, discrete, period T, K_I = 0, the model's Γ, the torque loop of `tl`; K_P, K_D, D_a,
// λ [k] to be filled.
ControllerParams base_params(const Model& model, double T, const TorqueLoopChoice& tl = {}) {
  ControllerParams p;
  p.T = T;
  p.K_P = p.K_D = p.D_a = p.lambda = p.K_I = Eigen::VectorXd::Zero(model.k);
  p.Gamma = model.Gamma;
  p.torque_loop = tl.loop;
  if (tl.loop == ControllerParams::TorqueLoop::passive) p.K_T = Eigen::VectorXd::Constant(model.k, tl.K_T);
  return p;
}

// Range of M_ii(q) and of 1/(M⁻¹)_ii(q) over n poses (the design pose set's construction).
void inertia_ranges(const Model& model, int n, std::vector<JointGainDesign>& joints) {
  const int k = model.k;
  joints.resize(static_cast<std::size_t>(k));
  Data d(model);
  for (auto& j : joints) {
    j.M_min = j.M_eff_min = std::numeric_limits<double>::infinity();
    j.M_max = 0.0;
  }
  for (const Eigen::VectorXd& q : design_poses(model, std::max(n, 1))) {
    const Eigen::MatrixXd& M = crba(model, d, q);
    const Eigen::MatrixXd Minv = M.llt().solve(Eigen::MatrixXd::Identity(k, k));
    for (int i = 0; i < k; ++i) {
      JointGainDesign& j = joints[static_cast<std::size_t>(i)];
      j.M_min = std::min(j.M_min, M(i, i));
      j.M_max = std::max(j.M_max, M(i, i));
      // the inertia of joint i's link mode with the coupling of M⁻¹ (Gershgorin row of K_t^½ M⁻¹ K_t^½)
      double row = 0.0;
      for (int c = 0; c < k; ++c) row += std::abs(Minv(i, c)) * std::sqrt(model.K_t[c] / model.K_t[i]);
      j.M_eff_min = std::min(j.M_eff_min, 1.0 / row);
    }
  }
}

// Gains of joint i from its bandwidth ω and its chosen D_a (file comment of the header), into
// entry `at` of p.
void joint_gains(const JointGainDesign& jd, double omega, ControllerParams& p, const GainDesignOptions& opt, int at) {
  p.K_P[at] = jd.M_max * omega * omega;
  p.K_D[at] = 2.0 * opt.zeta_position * jd.M_max * omega;
  // λ = K_D/K_P (property (v)), and no shorter than the time constant the saturated torque Γ can
  // hold on the sliding surface after a jump of opt.jump: λ ≥ √(2 M̄ Δ / Γ)
  p.lambda[at] = std::max(p.K_D[at] / p.K_P[at], std::sqrt(2.0 * jd.M_max * opt.jump / p.Gamma[at]));
  p.D_a[at] = jd.D_a;
}

// A single joint carrying inertia m about its axis, gravity off, with actuator i of model.
Model single_joint(const Model& model, int i, double m) {
  Model s;
  s.name = model.name + "_joint" + std::to_string(i + 1);
  s.source = "reduced single-joint model of " + model.name;
  s.k = 1;
  Link l;
  l.joint_name = model.links[static_cast<std::size_t>(i)].joint_name;
  l.body_name = "reduced";
  l.mass = 1.0;
  l.inertia = Eigen::Vector3d(m, m, m).asDiagonal();
  s.links = {l};
  s.gravity.setZero();
  for (auto [dst, src] : {std::pair{&s.K_t, &model.K_t}, {&s.D_t, &model.D_t}, {&s.B, &model.B}, {&s.D_m, &model.D_m},
                          {&s.Gamma, &model.Gamma}})
    *dst = Eigen::VectorXd::Constant(1, (*src)[i]);
  s.q_min = Eigen::VectorXd::Constant(1, -3.14159265358979323846);
  s.q_max = Eigen::VectorXd::Constant(1, 3.14159265358979323846);
  require_valid_model(s, 8);
  return s;
}

// Does joint i with bandwidth ω pass the checks on its reduced loops (inertia M_eff_min and M_max)?
bool reduced_passes(const std::vector<Model>& reduced, const JointGainDesign& jd, double omega, double T,
                    const LqWeights& w, const TorqueLoopChoice& tl, const GainDesignOptions& opt,
                    std::vector<PlantLinearisation>& plants) {
  plants.resize(reduced.size());
  for (std::size_t r = 0; r < reduced.size(); ++r) {
    const Model& s = reduced[r];
    ControllerParams p = base_params(s, T, tl);
    p.lq = w;
    joint_gains(jd, omega, p, opt, 0);
    const LqDesign lq = design_lq(s.K_t, s.D_t, s.B, p.lq);
    const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(1);
    std::vector<double> zeta(1, 1.0);
    for (double f : {1.0, opt.margin, 1.0 / opt.margin}) {
      const ControllerParams pf = scaled(p, f);
      SampledLoopMap phi = make_map(s, pf, opt.integrator);
      const PoseCheck c = check_pose(s, phi, pf, lq, q0, opt.integrator, plants[r], f == 1.0);
      if (!(c.rho < 1.0)) return false;
      if (f == 1.0 && dominant_damping(c.modes, {omega}, opt.dominance, zeta) < opt.min_damping) return false;
    }
  }
  return true;
}

// The D_a (from damping_factors · √(K_t B), at most d_max B/T) and the largest ω ≤ omega_cap with
// which joint i passes its reduced loops (inertia M_eff_min and M_max) under LQ weights w; ω = 0 if none.
std::pair<double, double> search_joint(const Model& model, int i, const JointGainDesign& jd0, double T,
                                       const LqWeights& w, const TorqueLoopChoice& tl, const GainDesignOptions& opt,
                                       double omega_cap) {
  const std::vector<Model> reduced = {single_joint(model, i, jd0.M_eff_min), single_joint(model, i, jd0.M_max)};
  std::vector<PlantLinearisation> plants;
  const double d_cap = opt.d_max * model.B[i] / T, d0 = std::sqrt(model.K_t[i] * model.B[i]);
  double best_w = 0.0, best_d = 0.0;
  for (double f : opt.damping_factors) {
    JointGainDesign trial = jd0;
    trial.D_a = std::min(f * d0, d_cap);
    // geometric descent from ω_max to the first passing ω, then bisection in log ω
    double hi = omega_cap, lo = hi;
    int steps = 0;
    while (!reduced_passes(reduced, trial, lo, T, w, tl, opt, plants) && ++steps <= opt.search_steps) {
      hi = lo;
      lo *= 0.5;
    }
    if (steps > opt.search_steps) continue;
    for (int b = 0; b < 4 && hi > lo * 1.05; ++b) {
      const double mid = std::sqrt(hi * lo);
      (reduced_passes(reduced, trial, mid, T, w, tl, opt, plants) ? lo : hi) = mid;
    }
    if (lo > best_w * 1.02) {
      best_w = lo;
      best_d = trial.D_a;
    }
    if (trial.D_a >= d_cap) break;
  }
  return {best_w, best_d};
}

}  // namespace

std::vector<Eigen::VectorXd> design_poses(const Model& model, int n, const std::vector<Eigen::VectorXd>& extra) {
  const int k = model.k;
  if (k > static_cast<int>(std::size(kPrimes))) throw InputError("", "k", "gain design supports up to 24 joints");
  std::vector<Eigen::VectorXd> poses;
  // the range centre: q = 0 when it lies inside the range
  Eigen::VectorXd c = Eigen::VectorXd::Zero(k).cwiseMax(model.q_min).cwiseMin(model.q_max);
  poses.push_back(c);
  for (long i = 1; i < n; ++i) {
    Eigen::VectorXd q(k);
    for (int j = 0; j < k; ++j) q[j] = model.q_min[j] + (model.q_max[j] - model.q_min[j]) * radical_inverse(i, kPrimes[j]);
    poses.push_back(q);
  }
  for (const Eigen::VectorXd& e : extra) {
    if (e.size() != k) throw InputError("", "poses", "expected " + std::to_string(k) + " joint positions per pose");
    if (!e.allFinite()) throw InputError("", "poses", "a pose is not finite");
    const Eigen::VectorXd q = e.cwiseMax(model.q_min).cwiseMin(model.q_max);
    // skip a pose already in the set
    bool dup = false;
    for (const Eigen::VectorXd& p : poses) dup = dup || (p - q).lpNorm<Eigen::Infinity>() < 1e-9;
    if (!dup) poses.push_back(q);
  }
  return poses;
}


namespace {

// work(first, stride) on `threads` threads (0: one per core, at most n), worker w taking
// first = w and stride = the number of workers; the calling thread is worker 0. The first
// exception of any worker is rethrown after all have finished.
void parallel_strided(std::size_t n, int threads, const std::function<void(std::size_t, std::size_t)>& work) {
  std::size_t nw = threads > 0 ? static_cast<std::size_t>(threads) : std::max(1u, std::thread::hardware_concurrency());
  nw = std::max<std::size_t>(1, std::min(nw, n));
  std::vector<std::exception_ptr> errors(nw);
  auto run = [&](std::size_t w) {
    try {
      work(w, nw);
    } catch (...) {
      errors[w] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t w = 1; w < nw; ++w) pool.emplace_back(run, w);
  run(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

// One pass of the verification: ρ and dominant damping at every pose for the gains ×1, ×margin,
// ×1/margin (out's figures); blame.count[i] counts the failures whose mode is dominated by joint i,
// blame.cap[i] is the bandwidth below which joint i's failing resonances stop being dominant.
struct Blame {
  std::vector<int> count;    // [k]
  std::vector<double> cap;   // [k] rad/s (+∞: no resonance found)
};

bool verify(const Model& model, const ControllerParams& params, const std::vector<Eigen::VectorXd>& poses,
            const GainDesignOptions& opt, GainDesign& out, Blame& blame, std::vector<PlantLinearisation>& plants) {
  const int k = model.k;
  const LqDesign lq = design_lq(model.K_t, model.D_t, model.B, params.lq);
  blame.count.assign(static_cast<std::size_t>(k), 0);
  blame.cap.assign(static_cast<std::size_t>(k), std::numeric_limits<double>::infinity());
  plants.resize(poses.size());
  std::vector<double> zeta(static_cast<std::size_t>(k), 1.0);
  // dominant modes: slower than `dominance` times the rigid-loop bandwidth √(K_P / M̄) of their joint
  std::vector<double> omega(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) omega[static_cast<std::size_t>(i)] = std::sqrt(params.K_P[i] / out.joints[static_cast<std::size_t>(i)].M_max);
  out.spectral_radius = out.spectral_radius_high = out.spectral_radius_low = 0.0;
  out.min_damping = 1.0;
  out.worst_pose = poses.front();
  // the joints owning the failing modes: every mode with |z| ≥ 1, or every dominant mode with
  // ζ < min_damping (each joint counted once per pose)
  // A poorly damped dominant mode well above its joint's bandwidth (ω_n > 2 ω_j) is not the joint's
  // own PD mode but a resonance of the link on its spring or of the coupled links, whose damping
  // the joint's gains barely move: the joint's bandwidth is capped so that the mode is no longer
  // dominant (ω_j < ω_n / dominance).
  auto blame_mode = [&](const std::vector<Mode>& modes, bool damping) {
    std::vector<bool> hit(static_cast<std::size_t>(k), false);
    for (const Mode& m : modes) {
      const bool fails = damping ? is_dominant(m, omega, opt.dominance) && m.damping_ratio < opt.min_damping
                                 : !(m.magnitude < 1.0);
      const int j = fails ? mode_joint(m, k) : -1;
      if (j < 0) continue;
      const auto ju = static_cast<std::size_t>(j);
      hit[ju] = true;
      if (damping && m.natural_frequency > 2.0 * omega[ju])
        blame.cap[ju] = std::min(blame.cap[ju], 0.95 * m.natural_frequency / opt.dominance);
    }
    for (int j = 0; j < k; ++j) blame.count[static_cast<std::size_t>(j)] += hit[static_cast<std::size_t>(j)] ? 1 : 0;
  };
  const ControllerParams p_hi = scaled(params, opt.margin), p_lo = scaled(params, 1.0 / opt.margin);
  // every pose at ×1, ×margin, ×1/margin, spread over the threads (each with its own maps; every
  // map evaluation starts from a reset, so a pose's result does not depend on which thread or
  // in which order), then reduced below in pose order
  struct PoseResult {
    PoseCheck c, hi, lo;
  };
  std::vector<PoseResult> results(poses.size());
  parallel_strided(poses.size(), opt.threads, [&](std::size_t first, std::size_t stride) {
    SampledLoopMap phi = make_map(model, params, opt.integrator), phi_hi = make_map(model, p_hi, opt.integrator),
                   phi_lo = make_map(model, p_lo, opt.integrator);
    for (std::size_t i = first; i < poses.size(); i += stride) {
      results[i].c = check_pose(model, phi, params, lq, poses[i], opt.integrator, plants[i]);
      results[i].hi = check_pose(model, phi_hi, p_hi, lq, poses[i], opt.integrator, plants[i], false);
      results[i].lo = check_pose(model, phi_lo, p_lo, lq, poses[i], opt.integrator, plants[i], false);
    }
  });
  for (const Eigen::VectorXd& q : poses) {
    const PoseResult& r = results[static_cast<std::size_t>(&q - poses.data())];
    const PoseCheck& c = r.c;
    if (c.rho > out.spectral_radius) {
      out.spectral_radius = c.rho;
      out.worst_pose = q;
    }
    const double z = dominant_damping(c.modes, omega, opt.dominance, zeta);
    out.min_damping = std::min(out.min_damping, z);
    if (!(c.rho < 1.0)) blame_mode(c.modes, false);
    else if (z < opt.min_damping) blame_mode(c.modes, true);
    for (double f : {opt.margin, 1.0 / opt.margin}) {
      const PoseCheck& cf = f > 1.0 ? r.hi : r.lo;
      (f > 1.0 ? out.spectral_radius_high : out.spectral_radius_low) =
          std::max(f > 1.0 ? out.spectral_radius_high : out.spectral_radius_low, cf.rho);
      if (!(cf.rho < 1.0)) blame_mode(cf.modes, false);
    }
  }
  for (int i = 0; i < k; ++i) out.joints[static_cast<std::size_t>(i)].damping = zeta[static_cast<std::size_t>(i)];
  return out.spectral_radius < 1.0 && out.spectral_radius_high < 1.0 && out.spectral_radius_low < 1.0 &&
         out.min_damping >= opt.min_damping;
}

void check_inputs(const Model& model, double T, const GainDesignOptions& opt) {
  validate_sample_period(T);
  if (model.k < 1) throw InputError("", "model", "the robot has no joints");
  if (opt.poses < 1) throw InputError("", "poses", "expected at least 1 pose");
  if (!(opt.margin >= 1.0) || !std::isfinite(opt.margin)) throw InputError("", "margin", "expected a finite factor >= 1");
  if (!(opt.backoff > 0.0 && opt.backoff < 1.0)) throw InputError("", "backoff", "expected a factor in (0, 1)");
}

}  // namespace

bool check_gains(const Model& model, const ControllerParams& params, const std::vector<Eigen::VectorXd>& poses,
                 const GainDesignOptions& opt, GainDesign& out) {
  check_inputs(model, params.T, opt);
  if (poses.empty()) throw InputError("", "poses", "expected at least 1 pose");
  validate_params(model, params);
  inertia_ranges(model, opt.inertia_samples, out.joints);
  Blame blame;
  std::vector<PlantLinearisation> plants;
  return verify(model, params, poses, opt, out, blame, plants);
}

namespace {

// The design of design_gains for one torque loop (its steps 1 and 2), accounted into out.
GainDesign design_for(const Model& model, double T, const GainDesignOptions& opt, const TorqueLoopChoice& tl) {
  const auto t0 = std::chrono::steady_clock::now();
  const int k = model.k;
  const bool passive = tl.loop == ControllerParams::TorqueLoop::passive;
  GainDesign out;
  out.params = base_params(model, T, tl);
  out.params.lq = opt.lq;
  out.poses = design_poses(model, opt.poses, opt.extra_poses);
  inertia_ranges(model, opt.inertia_samples, out.joints);
  out.account.push_back(fmt("%s: %d joints, T = %g ms, %zu poses (%d spread over the joint ranges + %zu given)",
                            model.name.c_str(), k, T * 1e3, out.poses.size(), opt.poses,
                            out.poses.size() - static_cast<std::size_t>(std::min<std::size_t>(out.poses.size(), static_cast<std::size_t>(opt.poses)))));
  // 1. per candidate μ and per joint: D_a and the largest ω that pass on the reduced single-joint
  // loops; the μ with the largest geometric mean of the joints' ω (every joint passing) is kept
  // (the passive loop does not use the LQ design: one candidate)
  std::vector<double> mus;
  if (!passive)
    for (double m : opt.mu_T) mus.push_back(m / T);
  if (mus.empty()) mus.push_back(opt.lq.mu);
  double best_score = -std::numeric_limits<double>::infinity();
  std::vector<JointGainDesign> best_joints;
  // every (μ, joint) search is independent: spread over the threads, read back in order
  const std::size_t nk = static_cast<std::size_t>(k);
  std::vector<std::pair<double, double>> searched(mus.size() * nk);
  parallel_strided(searched.size(), opt.threads, [&](std::size_t first, std::size_t stride) {
    for (std::size_t t = first; t < searched.size(); t += stride) {
      LqWeights w = opt.lq;
      w.mu = mus[t / nk];
      const int i = static_cast<int>(t % nk);
      searched[t] = search_joint(model, i, out.joints[t % nk], T, w, tl, opt, opt.omega_max_T / T);
    }
  });
  for (std::size_t m = 0; m < mus.size(); ++m) {
    const double mu = mus[m];
    LqWeights w = opt.lq;
    w.mu = mu;
    std::vector<JointGainDesign> joints = out.joints;
    double score = 0.0;
    int failed = 0;
    for (int i = 0; i < k; ++i) {
      JointGainDesign& jd = joints[static_cast<std::size_t>(i)];
      const auto [best_w, best_d] = searched[m * nk + static_cast<std::size_t>(i)];
      jd.D_a = best_d;
      jd.omega_reduced = jd.omega = best_w;
      if (best_w == 0.0) ++failed;
      else score += std::log(best_w);
    }
    const double gmean = failed < k ? std::exp(score / (k - failed)) : 0.0;
    out.account.push_back(passive ? fmt("passive torque loop, K_T = %g: %d of %d joints pass their reduced loops, geometric "
                                        "mean omega %.4g rad/s", tl.K_T, k - failed, k, gmean)
                                  : fmt("mu = %.4g 1/s: %d of %d joints pass their reduced loops, geometric mean omega %.4g "
                                        "rad/s", mu, k - failed, k, gmean));
    // fewer failing joints first, then the larger geometric mean
    score = -1e3 * failed + score / k;
    if (score > best_score) {
      best_score = score;
      best_joints = joints;
      out.params.lq = w;
    }
  }
  out.joints = best_joints;
  for (int i = 0; i < k; ++i) {
    JointGainDesign& jd = out.joints[static_cast<std::size_t>(i)];
    if (jd.omega_reduced > 0.0) continue;
    const double w_floor = opt.omega_max_T / T * std::pow(0.5, opt.search_steps);
    out.account.push_back(fmt("joint %d: no D_a and no bandwidth down to %.3g rad/s pass on its reduced loop (K_t %g, "
                              "B %g, M_ii %.3g..%.3g kg m^2, T = %g ms)",
                              i + 1, w_floor, model.K_t[i], model.B[i], jd.M_min, jd.M_max, T * 1e3));
    jd.omega_reduced = jd.omega = w_floor;
  }
  if (!passive)
    out.account.push_back(fmt("torque loop: LQ with mu = %.4g 1/s (q_phi %g, q_dphi %g, q_tauI %g, r %g)", out.params.lq.mu,
                              out.params.lq.q_phi, out.params.lq.q_dphi, out.params.lq.q_tauI, out.params.lq.r));
  const double t_reduced = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // 2. the full loop over the poses; back off the joints that own the failing modes
  // (each round screens every 4th pose first; the full set is checked when the screen passes and
  // for the figures reported)
  std::vector<Eigen::VectorXd> screen;
  for (std::size_t j = 0; j < out.poses.size(); j += 4) screen.push_back(out.poses[j]);
  Blame blame;
  // the plant linearisation of each pose, shared by every gain set and round
  std::vector<PlantLinearisation> plants_screen, plants_all;
  for (int round = 0;; ++round) {
    for (int i = 0; i < k; ++i) joint_gains(out.joints[static_cast<std::size_t>(i)], out.joints[static_cast<std::size_t>(i)].omega, out.params, opt, i);
    const bool last = round >= opt.max_backoff;
    out.ok = verify(model, out.params, screen, opt, out, blame, plants_screen);
    if (out.ok || last) out.ok = verify(model, out.params, out.poses, opt, out, blame, plants_all);
    if (out.ok || last) break;
    bool any = false;
    // a blamed joint searches its reduced loops again below backoff · ω, and below the cap of its
    // resonances (D_a chosen anew)
    for (int i = 0; i < k; ++i)
      if (blame.count[static_cast<std::size_t>(i)] > 0) {
        JointGainDesign& jd = out.joints[static_cast<std::size_t>(i)];
        const double below = std::min(opt.backoff * jd.omega, blame.cap[static_cast<std::size_t>(i)]);
        const auto [w, d] = search_joint(model, i, jd, T, out.params.lq, tl, opt, below);
        jd.omega = w > 0.0 ? w : below;
        if (w > 0.0) jd.D_a = d;
        ++jd.backoffs;
        any = true;
      }
    // no joint identified: all of them
    if (!any)
      for (auto& j : out.joints) {
        j.omega *= opt.backoff;
        ++j.backoffs;
      }
  }
  for (int i = 0; i < k; ++i) {
    const JointGainDesign& jd = out.joints[static_cast<std::size_t>(i)];
    JointGainDesign& w = out.joints[static_cast<std::size_t>(i)];
    w.K_P = out.params.K_P[i];
    w.K_D = out.params.K_D[i];
    w.D_a = out.params.D_a[i];
    w.lambda = out.params.lambda[i];
    out.account.push_back(fmt("joint %d: M_ii %.4g..%.4g kg m^2 (FL sees >= %.4g), K_t %g, B %g: omega %.4g rad/s "
                              "(reduced loop %.4g, %d back-offs) -> K_P %.4g, K_D %.4g, D_a %.4g, lambda %.4g s, zeta %.3f",
                              i + 1, jd.M_min, jd.M_max, jd.M_eff_min, model.K_t[i], model.B[i], jd.omega,
                              jd.omega_reduced, jd.backoffs, w.K_P, w.K_D, w.D_a, w.lambda, jd.damping));
  }
  out.account.push_back(fmt("spectral radius over the poses: %.6f (gains x%g: %.6f, x%g: %.6f); dominant damping >= %.3f",
                            out.spectral_radius, opt.margin, out.spectral_radius_high, 1.0 / opt.margin,
                            out.spectral_radius_low, out.min_damping));
  if (!out.ok)
    out.account.push_back(fmt("targets NOT met after %d back-off rounds (stable %s, margins %s, damping %s >= %g)",
                              opt.max_backoff, out.spectral_radius < 1 ? "yes" : "no",
                              out.spectral_radius_high < 1 && out.spectral_radius_low < 1 ? "yes" : "no",
                              out.min_damping >= opt.min_damping ? "yes" : "no", opt.min_damping));
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.account.push_back(fmt("time: %.2f s (reduced loops %.2f s, full loop %.2f s)", out.seconds, t_reduced,
                            out.seconds - t_reduced));
  return out;
}

}  // namespace

GainDesign design_gains(const Model& model, double T, const GainDesignOptions& opt) {
  check_inputs(model, T, opt);
  GainDesign out = design_for(model, T, opt, {});
  if (out.ok || !opt.passive_fallback) return out;
  // eq. (31) missed a target: the passive loop, whose motor PD does not cancel the link's
  // dynamics (docs/gain_design.md, "The torque loop")
  GainDesign alt = design_for(model, T, opt, {ControllerParams::TorqueLoop::passive, opt.passive_K_T});
  alt.account.insert(alt.account.begin(), out.account.begin(), out.account.end());
  alt.account.insert(alt.account.begin() + static_cast<std::ptrdiff_t>(out.account.size()),
                     alt.ok ? "eq. (31) missed its targets: designed on the passive torque loop instead"
                            : "eq. (31) missed its targets, and so did the passive torque loop:");
  alt.seconds += out.seconds;
  if (alt.ok) return alt;
  // neither met its targets: eq. (31)'s design, with both accounts
  out.account = std::move(alt.account);
  out.seconds = alt.seconds;
  return out;
}

bool is_compact4(const Model& m) {
  if (m.k != 4 || m.links.size() != 4) return false;
  auto near = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)); };
  auto near_v = [&](const Eigen::VectorXd& a, std::initializer_list<double> b) {
    if (a.size() != static_cast<Eigen::Index>(b.size())) return false;
    Eigen::Index i = 0;
    for (double v : b)
      if (!near(a[i++], v)) return false;
    return true;
  };
  // chain and bodies (docs/model.md): axis, origin, mass, CoM, principal inertias
  struct Body {
    Eigen::Vector3d axis, p0;
    double mass;
    Eigen::Vector3d com, inertia;
  };
  const Body bodies[4] = {{{0, 1, 0}, {0, 0, 0}, 0.5, {0, 0, 0}, {0.001, 0.001, 0.001}},
                          {{1, 0, 0}, {0, 0, 0}, 0.5, {0, 0, 0}, {0.001, 0.001, 0.001}},
                          {{0, 0, 1}, {0, 0, 0}, 2.5, {0, 0, -0.12}, {0.020, 0.020, 0.004}},
                          {{0, 1, 0}, {0, 0, -0.30}, 1.5, {0, 0, -0.16}, {0.012, 0.012, 0.0015}}};
  for (int i = 0; i < 4; ++i) {
    const Link& l = m.links[static_cast<std::size_t>(i)];
    const Body& b = bodies[i];
    const Eigen::Matrix3d I = b.inertia.asDiagonal();
    if (!l.R0.isApprox(Eigen::Matrix3d::Identity(), 1e-12) || (l.axis - b.axis).norm() > 1e-9 ||
        (l.p0 - b.p0).norm() > 1e-9 || !near(l.mass, b.mass) || (l.com - b.com).norm() > 1e-9 ||
        (l.inertia - I).norm() > 1e-9 * I.norm())
      return false;
  }
  const double pi = 3.14159265358979;
  return (m.gravity - Eigen::Vector3d(0, 0, -9.81)).norm() <= 1e-9 && near_v(m.K_t, {188, 188, 103, 103}) &&
         near_v(m.D_t, {2, 2, 1, 1}) && near_v(m.B, {0.6, 0.6, 0.1, 0.1}) && near_v(m.D_m, {1, 1, 0.5, 0.5}) &&
         near_v(m.Gamma, {30, 30, 15, 15}) && near_v(m.q_min, {-pi, -pi, -pi, -pi}) && near_v(m.q_max, {pi, pi, pi, pi});
}

ControllerParams default_params(const Model& model, double T, const GainDesignOptions& opt) {
  if (is_compact4(model)) {
    ControllerParams p = paper_params(model);
    p.T = T;
    return p;
  }
  GainDesign d = design_gains(model, T, opt);
  if (!d.ok) {
    std::string why;
    for (const std::string& line : d.account) why += "\n  " + line;
    throw DesignError("default gains for " + model.name + " at T = " + fmt("%g", T) +
                      " s: the gain design missed its targets (docs/gain_design.md); give the gains explicitly or "
                      "choose another T:" + why);
  }
  return d.params;
}

}  // namespace psmc
