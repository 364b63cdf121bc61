// The oscillation detector and the safe-state damping bound (docs/controllers.md).
#include "psmc/control/safety.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/errors.hpp"

namespace psmc {

void validate_oscillation(const OscillationOptions& o) {
  if (!std::isfinite(o.amplitude) || !(o.amplitude > 0.0))
    throw InputError("", "oscillation", "amplitude must be a finite fraction of the torque limit > 0, got " +
                                            std::to_string(o.amplitude));
  if (o.samples < 0 || o.samples > 1000000)
    throw InputError("", "oscillation", "samples must be in [0, 1000000] (0: detector off), got " +
                                            std::to_string(o.samples));
}

OscillationDetector::OscillationDetector(const Eigen::VectorXd& amplitude, int samples)
    : threshold_(2.0 * amplitude),
      prev_(Eigen::VectorXd::Zero(amplitude.size())),
      d_prev_(Eigen::VectorXd::Zero(amplitude.size())),
      run_(Eigen::VectorXi::Zero(amplitude.size())),
      samples_(samples) {}

void OscillationDetector::reset() noexcept {
  run_.setZero();
  d_prev_.setZero();
  n_ = 0;
  fired_ = false;
  joint_ = -1;
  longest_ = 0;
}

void OscillationDetector::set_amplitude(const VecRef& amplitude) noexcept {
  // threshold = 2 A, as at construction; a size mismatch keeps the old thresholds
  if (amplitude.size() == threshold_.size()) threshold_ = 2.0 * amplitude;
}

bool OscillationDetector::update(const VecRef& tau) noexcept {
  if (samples_ <= 0) return false;
  for (Eigen::Index i = 0; i < tau.size(); ++i) {
    // d_n = τ(n) − τ(n−1); an alternation reverses a counted change with a counted change
    const double d = n_ > 0 ? tau[i] - prev_[i] : 0.0;
    const bool big = std::abs(d) >= threshold_[i];
    const bool alternates = big && std::abs(d_prev_[i]) >= threshold_[i] && (d > 0.0) != (d_prev_[i] > 0.0);
    run_[i] = alternates ? run_[i] + 1 : 0;
    longest_ = std::max(longest_, run_[i]);
    if (!fired_ && run_[i] >= samples_) {
      fired_ = true;
      joint_ = static_cast<int>(i);
    }
    d_prev_[i] = big ? d : 0.0;
    prev_[i] = tau[i];
  }
  ++n_;
  return fired_;
}

double deadbeat_damping(double B, double D_m, double T) {
  // ρ = 0 ⇔ D = D_m e^{−aT}/(1 − e^{−aT}) = D_m/(e^{aT} − 1), a = D_m/B; B/T in the limit D_m → 0
  const double aT = D_m * T / B;
  return aT > 1e-12 ? D_m / std::expm1(aT) : B / T;
}

namespace {

// Radical inverse of n in base b (Halton sequence), in [0, 1).
double radical_inverse(long n, int b) {
  double x = 0.0, f = 1.0 / b;
  for (; n > 0; n /= b, f /= b) x += f * static_cast<double>(n % b);
  return x;
}

// The first k primes (bases of a k-dimensional Halton sequence).
std::vector<int> primes(int k) {
  std::vector<int> p;
  for (int c = 2; static_cast<int>(p.size()) < k; ++c)
    if (std::none_of(p.begin(), p.end(), [c](int d) { return c % d == 0; })) p.push_back(c);
  return p;
}

}  // namespace

Eigen::VectorXd safe_state_damping(const Model& model, const Eigen::VectorXd& D_a, double T, int poses) {
  const int k = model.k;
  // max over poses of (M⁻¹(q))_ii: the lightest the link gets (mid-range pose + Halton points)
  Data data(model);
  Eigen::VectorXd inv_m_max = Eigen::VectorXd::Zero(k);
  const std::vector<int> base = primes(k);
  Eigen::VectorXd q = 0.5 * (model.q_min + model.q_max);
  for (int j = 0; j <= poses; ++j) {
    if (j > 0)
      for (int i = 0; i < k; ++i)
        q[i] = model.q_min[i] + radical_inverse(j, base[static_cast<std::size_t>(i)]) * (model.q_max[i] - model.q_min[i]);
    const Eigen::MatrixXd Minv = crba(model, data, q).llt().solve(Eigen::MatrixXd::Identity(k, k));
    inv_m_max = inv_m_max.cwiseMax(Minv.diagonal());
  }
  Eigen::VectorXd D(k);
  for (int i = 0; i < k; ++i) {
    // ω_i T of the fastest mode the motor's velocity feedback takes part in
    const double omega_T = std::sqrt(model.K_t[i] * (1.0 / model.B[i] + inv_m_max[i])) * T;
    double cap = deadbeat_damping(model.B[i], model.D_m[i], T);
    if (omega_T > 1.0) cap = std::min(cap, model.D_m[i] + model.D_t[i]);
    D[i] = std::min(D_a[i], cap);
  }
  return D;
}

}  // namespace psmc
