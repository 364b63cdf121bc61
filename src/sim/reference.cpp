// Reference trajectories (docs/method.md §6 sampling rules).
#include "psmc/sim/reference.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace psmc {

ReferenceTerm ReferenceTerm::constant(double v) {
  ReferenceTerm r;
  r.kind = Kind::constant;
  r.value = v;
  return r;
}

ReferenceTerm ReferenceTerm::step(double t_e, double J) {
  ReferenceTerm r;
  r.kind = Kind::step;
  r.time = t_e;
  r.size = J;
  return r;
}

ReferenceTerm ReferenceTerm::ramp(double t0, double slope, double t_end) {
  ReferenceTerm r;
  r.kind = Kind::ramp;
  r.time = t0;
  r.slope = slope;
  r.end = t_end;
  return r;
}

ReferenceTerm ReferenceTerm::sine(double A, double f, double phase, double t0) {
  ReferenceTerm r;
  r.kind = Kind::sine;
  r.amplitude = A;
  r.frequency = f;
  r.phase = phase;
  r.time = t0;
  return r;
}

long event_sample(double t_e, double T) { return std::lround(t_e / T); }

ReferenceTrajectory::ReferenceTrajectory(std::vector<JointReference> joints,
                                         std::shared_ptr<const ReferenceTable> table)
    : joints_(std::move(joints)), table_(std::move(table)) {}

ReferenceTrajectory ReferenceTrajectory::zero(int k) {
  return ReferenceTrajectory(std::vector<JointReference>(static_cast<std::size_t>(k)));
}

ReferenceTrajectory ReferenceTrajectory::held(const Eigen::VectorXd& q_d) {
  std::vector<JointReference> j(static_cast<std::size_t>(q_d.size()));
  for (Eigen::Index i = 0; i < q_d.size(); ++i) j[static_cast<std::size_t>(i)].terms = {ReferenceTerm::constant(q_d[i])};
  return ReferenceTrajectory(std::move(j));
}

ReferenceTrajectory ReferenceTrajectory::from_table(std::shared_ptr<const ReferenceTable> table) {
  std::vector<JointReference> j(table->columns.size());
  for (std::size_t i = 0; i < j.size(); ++i) j[i].column = static_cast<int>(i);
  return ReferenceTrajectory(std::move(j), std::move(table));
}

namespace {

// ω = 2πf and ψ = ω(t − t_0) + φ of a sine term, formed the same way by evaluate() and by the
// sampler's anchors (an anchor's ψ is evaluate()'s to the bit)
inline double sine_omega(const ReferenceTerm& term) { return 2.0 * std::numbers::pi * term.frequency; }
inline double sine_argument(const ReferenceTerm& term, double w, double t) { return w * (t - term.time) + term.phase; }

// Value and slope of a linearly interpolated table column at t (ends held, slope 0 outside).
void interpolate(const ReferenceTable& tab, int column, double t, double& v, double& dv) {
  const auto& ts = tab.t;
  const auto& ys = tab.columns[static_cast<std::size_t>(column)];
  if (t <= ts.front()) {
    v = ys.front();
    dv = 0.0;
    return;
  }
  if (t >= ts.back()) {
    v = ys.back();
    dv = 0.0;
    return;
  }
  // segment [t_i, t_{i+1}) containing t (right-continuous slope)
  const auto it = std::upper_bound(ts.begin(), ts.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - ts.begin()) - 1;
  dv = (ys[i + 1] - ys[i]) / (ts[i + 1] - ts[i]);
  v = ys[i] + dv * (t - ts[i]);
}

}  // namespace

ReferenceTrajectory ReferenceTrajectory::sampled(double T) const {
  ReferenceTrajectory out = *this;
  out.schedule_T_ = T;
  out.schedules_.assign(joints_.size(), StepSchedule{});
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    // (sample index, size) of every step, sorted by sample, then the running sums
    std::vector<std::pair<long, double>> steps;
    StepSchedule& sch = out.schedules_[j];
    for (const ReferenceTerm& term : joints_[j].terms) {
      if (term.kind == ReferenceTerm::Kind::step) steps.emplace_back(event_sample(term.time, T), term.size);
      else sch.smooth.push_back(term);
    }
    std::stable_sort(steps.begin(), steps.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    double sum = 0.0;
    for (const auto& [n_e, size] : steps) {
      sum += size;
      sch.sample.push_back(n_e);
      sch.level.push_back(sum);
    }
  }
  return out;
}

void ReferenceTrajectory::evaluate(long n, double t, double T, Reference& out) const {
  evaluate_with(n, t, T, out, nullptr);
}

void ReferenceTrajectory::evaluate_with(long n, double t, double T, Reference& out, std::size_t* step_count) const {
  // steps from the schedule of sampled(T) when it was built for this T
  const bool scheduled = !schedules_.empty() && T == schedule_T_;
  for (int j = 0; j < k(); ++j) {
    const JointReference& jr = joints_[static_cast<std::size_t>(j)];
    double v = 0.0, dv = 0.0;
    if (jr.column >= 0 && table_) interpolate(*table_, jr.column, t, v, dv);
    const std::vector<ReferenceTerm>* terms = &jr.terms;
    if (scheduled) {
      // sum of the steps with n_e ≤ n: the running sum at the last such step; then the other terms
      const StepSchedule& sch = schedules_[static_cast<std::size_t>(j)];
      std::size_t m;  // number of steps with n_e ≤ n
      if (step_count) {
        // walked from the previous call's count: forward while a step is due, back after a jump back
        m = step_count[j];
        while (m < sch.sample.size() && sch.sample[m] <= n) ++m;
        while (m > 0 && sch.sample[m - 1] > n) --m;
        step_count[j] = m;
      } else {
        m = static_cast<std::size_t>(std::upper_bound(sch.sample.begin(), sch.sample.end(), n) - sch.sample.begin());
      }
      if (m > 0) v += sch.level[m - 1];
      terms = &sch.smooth;
    }
    for (const ReferenceTerm& term : *terms) {
      switch (term.kind) {
        case ReferenceTerm::Kind::constant:
          v += term.value;
          break;
        case ReferenceTerm::Kind::step:
          // active from sample round(t_e/T) on; q̇_d of a step is 0 (docs/method.md §6)
          if (n >= event_sample(term.time, T)) v += term.size;
          break;
        case ReferenceTerm::Kind::ramp: {
          // q_d = slope·(clamp(t, t_0, t_end) − t_0), q̇_d = slope on [t_0, t_end)
          const double tc = std::clamp(t, term.time, std::max(term.time, term.end));
          v += term.slope * (tc - term.time);
          if (t >= term.time && t < term.end) dv += term.slope;
          break;
        }
        case ReferenceTerm::Kind::sine: {
          // q_d = A sin(2πf(t − t_0) + φ) from t_0 on, held at A sin(φ) before
          const double w = sine_omega(term);
          if (t >= term.time) {
            const double arg = sine_argument(term, w, t);
            v += term.amplitude * std::sin(arg);
            dv += term.amplitude * w * std::cos(arg);
          } else {
            v += term.amplitude * std::sin(term.phase);
          }
          break;
        }
      }
    }
    out.q_d[j] = v;
    out.dq_d[j] = dv;
  }
}

ReferenceSampler::ReferenceSampler(const ReferenceTrajectory& ref, double T) : T_(T) {
  // the sines to sines_, every other term (and a table column) stays in rest_
  std::vector<JointReference> joints = ref.joints();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    std::vector<ReferenceTerm> others;
    for (const ReferenceTerm& term : joints[j].terms) {
      if (term.kind != ReferenceTerm::Kind::sine) {
        others.push_back(term);
        continue;
      }
      Sine sn;
      sn.joint = static_cast<int>(j);
      sn.term = term;
      sn.w = sine_omega(term);
      sn.before = term.amplitude * std::sin(term.phase);
      sn.c1 = std::cos(sn.w * T);
      sn.s1 = std::sin(sn.w * T);
      sines_.push_back(sn);
    }
    joints[j].terms = std::move(others);
  }
  rest_ = ReferenceTrajectory(std::move(joints), ref.table_).sampled(T);
  step_count_.assign(rest_.joints().size(), 0);
}

void ReferenceSampler::at_sample(long n, Reference& out) {
  const double t = static_cast<double>(n) * T_;
  rest_.evaluate_with(n, t, T_, out, step_count_.data());
  for (Sine& sn : sines_) {
    // held at A sin(φ) before t_0 (as evaluate())
    if (t < sn.term.time) {
      out.q_d[sn.joint] += sn.before;
      sn.n = -1;
      continue;
    }
    if (sn.n >= 0 && n == sn.n + 1 && n % kAnchor != 0) {
      // ψ_n = ψ_{n−1} + ωT: turn the phasor by one sample
      const double c = sn.c * sn.c1 - sn.s * sn.s1;
      sn.s = sn.s * sn.c1 + sn.c * sn.s1;
      sn.c = c;
    } else {
      // anchor: ψ_n formed directly, as evaluate() does
      const double arg = sine_argument(sn.term, sn.w, t);
      sn.c = std::cos(arg);
      sn.s = std::sin(arg);
    }
    sn.n = n;
    const double A = sn.term.amplitude;
    out.q_d[sn.joint] += A * sn.s;
    out.dq_d[sn.joint] += A * sn.w * sn.c;
  }
}

double ReferenceTrajectory::first_step_time() const {
  double t = -1.0;
  for (const auto& jr : joints_)
    for (const auto& term : jr.terms)
      if (term.kind == ReferenceTerm::Kind::step && (t < 0.0 || term.time < t)) t = term.time;
  return t;
}

Eigen::VectorXd ReferenceTrajectory::jump_at(double t_e, double T) const {
  Eigen::VectorXd J = Eigen::VectorXd::Zero(k());
  const long n_e = event_sample(t_e, T);
  for (int j = 0; j < k(); ++j)
    for (const auto& term : joints_[static_cast<std::size_t>(j)].terms)
      if (term.kind == ReferenceTerm::Kind::step && event_sample(term.time, T) == n_e) J[j] += term.size;
  return J;
}

}  // namespace psmc
