// The plant interface (docs/method.md §1, eq. 3–5), its automatic sub-steps and the factory.
#include "psmc/sim/plant.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>

#include "psmc/dynamics/cholesky.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"
#include "psmc/model/model_key.hpp"
#include "psmc/sim/flexible_joint_plant.hpp"
#include "psmc/sim/mujoco/mujoco_plant.hpp"

namespace psmc {

namespace {

// The model's fastest modes (64 poses, once per plant or per choice of sub-steps): the frequency
// and the rate, so the eigenvalues without the vectors.
FastestMode fastest_modes(const Model& model) { return find_fastest_mode(model, 64, false); }

int substeps_for(double frequency, double rate, double T) {
  // the stricter of the oscillation and the decay-rate bounds, at least 1; a non-finite value
  // (an invalid model) leaves the choice to validation
  const double m = std::max(std::ceil(frequency * T / kRk4MaxFrequencyStep), std::ceil(rate * T / kRk4MaxRateStep));
  if (!std::isfinite(m) || m < 1.0) return 1;
  return m > 1e6 ? 1000000 : static_cast<int>(m);
}

int substeps_for(const FastestMode& f, double T) { return substeps_for(f.frequency, f.rate, T); }

// The eigenvalues s of the plant linearised at rest at one pose, built and solved exactly as
// find_fastest_mode does (the same operations, so the same values to the bit): x = [q; θ; q̇; θ̇]
// [4k], A [4k × 4k] with the motor rows of eq. (4) fixed and the link rows of eq. (3) at q.
class RestModes {
 public:
  explicit RestModes(const Model& model)
      : model_(model), k_(model.k), data_(model), A_(Eigen::MatrixXd::Zero(4 * k_, 4 * k_)), Minv_(k_, k_),
        K_(model.K_t.asDiagonal()), Dt_(model.D_t.asDiagonal()), es_(4 * k_) {
    const int k = k_;
    const Eigen::VectorXd Binv = model.B.cwiseInverse();
    A_.block(0, 2 * k, 2 * k, 2 * k).setIdentity();
    A_.block(3 * k, 0, k, k) = Binv.asDiagonal() * K_;
    A_.block(3 * k, k, k, k) = -(Binv.asDiagonal() * K_);
    A_.block(3 * k, 2 * k, k, k) = Binv.asDiagonal() * Dt_;
    A_.block(3 * k, 3 * k, k, k) = -(Binv.asDiagonal() * (Dt_ + Eigen::MatrixXd(model.D_m.asDiagonal())));
  }
  // largest |Im s| (frequency), largest |s| (rate) and −Re s of the mode of the largest |Im s|
  void solve(const Eigen::VectorXd& q, double& frequency, double& rate, double& sigma) {
    const int k = k_;
    crba(model_, data_, q);
    gravity_and_jacobian(model_, data_, q);
    Minv_ = data_.M.llt().solve(Eigen::MatrixXd::Identity(k, k));
    A_.block(2 * k, 0, k, k) = -Minv_ * (K_ + data_.dgdq);
    A_.block(2 * k, k, k, k) = Minv_ * K_;
    A_.block(2 * k, 2 * k, k, k) = -Minv_ * Dt_;
    A_.block(2 * k, 3 * k, k, k) = Minv_ * Dt_;
    es_.compute(A_, false);
    const Eigen::VectorXcd s = es_.eigenvalues();
    rate = s.cwiseAbs().maxCoeff();
    int i_max = 0;
    frequency = s.imag().cwiseAbs().maxCoeff(&i_max);
    sigma = -s[i_max].real();
  }

 private:
  const Model& model_;
  int k_;
  Data data_;
  Eigen::MatrixXd A_, Minv_;
  const Eigen::MatrixXd K_, Dt_;
  Eigen::EigenSolver<Eigen::MatrixXd> es_;
};

// P ≻ 0 [n × n symmetric]: its Cholesky factorisation has only finite positive pivots.
bool positive_definite(const Eigen::MatrixXd& P) {
  SmallCholesky chol(static_cast<int>(P.rows()));
  return chol.compute(P);
}

bool finite_vector(const Eigen::VectorXd& v, int k, double lower, bool strict) {
  if (v.size() != k || !v.allFinite()) return false;
  return strict ? (v.array() > lower).all() : (v.array() >= lower).all();
}

}  // namespace

int auto_substeps(const Model& model, double T) { return substeps_for(fastest_modes(model), T); }

ScaledSubsteps::ScaledSubsteps(const Model& base) : base_(base) {
  const int k = base.k;
  if (k <= 0 || static_cast<int>(base.links.size()) != k || !finite_vector(base.K_t, k, 0.0, true) ||
      !finite_vector(base.B, k, 0.0, true) || !finite_vector(base.D_t, k, 0.0, false) ||
      !finite_vector(base.D_m, k, 0.0, false))
    return;  // no poses: every model is auto_substeps itself
  // link i's mass alone (its M part and ∂g/∂q) and its inertia alone (its M part)
  std::vector<Model> mass_only(static_cast<std::size_t>(k), base), rot_only(static_cast<std::size_t>(k), base);
  for (std::size_t i = 0; i < static_cast<std::size_t>(k); ++i)
    for (std::size_t j = 0; j < static_cast<std::size_t>(k); ++j) {
      mass_only[i].links[j].inertia.setZero();
      rot_only[i].links[j].mass = 0.0;
      if (j != i) {
        mass_only[i].links[j].mass = 0.0;
        rot_only[i].links[j].inertia.setZero();
      }
    }
  std::vector<Data> dm, dr;
  for (std::size_t i = 0; i < static_cast<std::size_t>(k); ++i) {
    dm.emplace_back(mass_only[i]);
    dr.emplace_back(rot_only[i]);
  }
  RestModes modes(base);
  Data data(base);
  bool ok = true;
  for_each_sampled_pose(base, 64, [&](const Eigen::VectorXd& q) {
    Pose p;
    p.q = q;
    for (std::size_t i = 0; i < static_cast<std::size_t>(k); ++i) {
      p.M_mass.push_back(crba(mass_only[i], dm[i], q));
      p.M_rot.push_back(crba(rot_only[i], dr[i], q));
      gravity_and_jacobian(mass_only[i], dm[i], q);
      p.dgdq.push_back(dm[i].dgdq);
    }
    // M(q) ≻ 0 at every pose: then M'(q) ⪰ min(f, b) M(q) ≻ 0 for every scaling (the bounds need m > 0)
    Eigen::MatrixXd M = crba(base, data, q);
    const double margin = 1e-9 * M.cwiseAbs().maxCoeff();
    M.diagonal().array() -= margin;
    if (!(margin > 0.0) || !positive_definite(M)) ok = false;
    double w = 0.0, r = 0.0;
    modes.solve(q, w, r, p.sigma);
    if (!std::isfinite(w) || !std::isfinite(r) || !std::isfinite(p.sigma)) ok = false;
    p.need = std::max(w / kRk4MaxFrequencyStep, r / kRk4MaxRateStep);
    poses_.push_back(std::move(p));
  });
  if (!ok) {
    poses_.clear();
    return;
  }
  // the poses by the base's need, largest first: the one solved first, then those most likely
  // to raise the count (a pose not proved is solved, so the count reaches its value early)
  order_.resize(poses_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  std::stable_sort(order_.begin(), order_.end(), [this](int a, int c) {
    return poses_[static_cast<std::size_t>(a)].need > poses_[static_cast<std::size_t>(c)].need;
  });
}

bool ScaledSubsteps::factors(const Model& m, Eigen::VectorXd& f, Eigen::VectorXd& b) const {
  return link_scale_factors(base_, m, f, b);
}

int ScaledSubsteps::substeps(const Model& m, double T, Stats* stats) const {
  auto full = [&] {
    if (stats) *stats = {static_cast<int>(poses_.size()), true};
    return auto_substeps(m, T);
  };
  const int k = base_.k;
  Eigen::VectorXd f, b;
  if (poses_.empty() || !(T > 0.0) || !std::isfinite(T) || !factors(m, f, b) || !finite_vector(m.K_t, k, 0.0, true) ||
      !finite_vector(m.B, k, 0.0, true) || !finite_vector(m.D_t, k, 0.0, false) || !finite_vector(m.D_m, k, 0.0, false))
    return full();
  RestModes modes(m);
  double frequency = 0.0, rate = 0.0;
  int solved = 0;
  // the eigenvalues at pose p (find_fastest_mode's maxima over the poses solved so far)
  auto solve = [&](const Pose& p, double& sigma) {
    double w = 0.0, r = 0.0;
    modes.solve(p.q, w, r, sigma);
    ++solved;
    frequency = std::max(frequency, w);
    rate = std::max(rate, r);
    return std::isfinite(w) && std::isfinite(r);
  };
  const Pose& first = poses_[static_cast<std::size_t>(order_[0])];
  double sigma_first = 0.0;
  if (!solve(first, sigma_first)) return full();
  int n = substeps_for(frequency, rate, T);
  // the α of the frequency bound at a pose: the base's −Re s there, times the ratio the first
  // pose shows between m and the base (any α is valid; the nearer the mode's own, the tighter)
  const double rho = first.sigma > 0.0 && sigma_first > 0.0 && std::isfinite(sigma_first) ? sigma_first / first.sigma : 1.0;
  constexpr double alpha_scale[] = {1.0, 0.97, 1.03, 0.92, 1.08, 0.5, 0.7, 0.85, 0.3, 0.0};
  // M̄, K̄, D̄ [2k × 2k] of the quadratic eigenvalue problem at a pose (ScaledSubsteps in plant.hpp)
  Eigen::MatrixXd Mb = Eigen::MatrixXd::Zero(2 * k, 2 * k), Kb = Mb, Db = Mb, P(2 * k, 2 * k);
  Mb.diagonal().tail(k) = m.B;
  Kb.block(0, k, k, k) = Kb.block(k, 0, k, k) = -m.K_t.asDiagonal().toDenseMatrix();
  Kb.block(k, k, k, k) = m.K_t.asDiagonal();
  Db.block(0, 0, k, k) = m.D_t.asDiagonal();
  Db.block(0, k, k, k) = Db.block(k, 0, k, k) = -m.D_t.asDiagonal().toDenseMatrix();
  Db.block(k, k, k, k) = (m.D_t + m.D_m).asDiagonal();
  const double sD = Db.cwiseAbs().maxCoeff();
  // a relative margin far above the round-off of M̄, K̄ (sums of the links' parts) and of the factorisations
  constexpr double rel = 1e-9;
  for (std::size_t o = 1; o < order_.size(); ++o) {
    if (n >= 1000000) return full();
    const Pose& p = poses_[static_cast<std::size_t>(order_[o])];
    auto M = Mb.topLeftCorner(k, k);
    auto G = Kb.topLeftCorner(k, k);
    M = f[0] * p.M_mass[0] + b[0] * p.M_rot[0];
    G = f[0] * p.dgdq[0];
    for (int l = 1; l < k; ++l) {
      const auto L = static_cast<std::size_t>(l);
      M += f[l] * p.M_mass[L] + b[l] * p.M_rot[L];
      G += f[l] * p.dgdq[L];
    }
    G.diagonal() += m.K_t;
    const double sM = Mb.cwiseAbs().maxCoeff(), sK = Kb.cwiseAbs().maxCoeff();
    // the bound's count: W and R a hair below n's limits, so |Im s| < W gives ceil(|Im s| T / 0.1) ≤ n
    const double W = kRk4MaxFrequencyStep * n / T * (1.0 - 1e-7), R = kRk4MaxRateStep * n / T * (1.0 - 1e-7);
    // |s| < R: R² M̄ − K̄ ≻ 0 (a complex s: |s|² = κ/m), R² M̄ − R D̄ + K̄ ≻ 0 and 2R M̄ − D̄ ≻ 0 (a real s:
    // m s² + d s + κ positive at ±R with its vertex −d/2m inside (−R, R), so both roots inside)
    P = R * R * Mb - Kb;
    P.diagonal().array() -= rel * (R * R * sM + sK);
    bool proved = positive_definite(P);
    if (proved) {
      P = R * R * Mb - R * Db + Kb;
      P.diagonal().array() -= rel * (R * R * sM + R * sD + sK);
      proved = positive_definite(P);
    }
    if (proved) {
      P = 2.0 * R * Mb - Db;
      P.diagonal().array() -= rel * (2.0 * R * sM + sD);
      proved = positive_definite(P);
    }
    // |Im s| < W: (W² − α²) M̄ − K̄ + α D̄ ≻ 0 for one α
    if (proved) {
      proved = false;
      for (std::size_t j = 0; j < std::size(alpha_scale) && !proved; ++j) {
        // near the oscillation's own −Re s, then across (0, W) for the poses whose fast real
        // modes (d/m large) need a larger α
        const double a = j < 5 ? alpha_scale[j] * rho * p.sigma : alpha_scale[j] * W;
        P = (W * W - a * a) * Mb - Kb + a * Db;
        P.diagonal().array() -= rel * ((W * W + a * a) * sM + sK + std::fabs(a) * sD);
        proved = positive_definite(P);
      }
    }
    if (proved) continue;
    // not proved: this pose's eigenvalues, and the count they give
    double sigma = 0.0;
    if (!solve(p, sigma)) return full();
    n = substeps_for(frequency, rate, T);
  }
  if (n >= 1000000) return full();
  if (stats) *stats = {solved, false};
  return n;
}

std::shared_ptr<const ScaledSubsteps> scaled_substeps(const Model& base) {
  // the fields ScaledSubsteps reads: the model's and its actuators' K_t, D_t, B, D_m
  return once_per_model<ScaledSubsteps>(base, true);
}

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
