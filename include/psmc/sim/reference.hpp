#pragma once
// Reference trajectories q_d(t), q̇_d(t) per joint (docs/simulator.md, docs/method.md §6).
//
// A joint's reference is a sum of terms (constant, step, ramp, sine) or one column of a
// table (CSV, linear interpolation). Sampling rule of docs/method.md §6: a step (a jump) at time t_e
// takes effect from sample n_e = round(t_e / T) on, and q̇_d of a step is 0; the smooth
// terms are evaluated analytically at the sample time t_n = n T.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"

namespace psmc {

/// One additive term of a joint reference.
struct ReferenceTerm {
  enum class Kind { constant, step, ramp, sine };
  Kind kind = Kind::constant;
  double value = 0.0;      ///< constant: q_d = value [rad]
  double time = 0.0;       ///< step: event time t_e [s]; ramp, sine: start time t_0 [s]
  double size = 0.0;       ///< step: jump J [rad]
  double slope = 0.0;      ///< ramp: q̇_d = slope on [t_0, t_end) [rad/s]
  double end = 1e300;      ///< ramp: end time t_end (the ramp holds its final value after) [s]
  double amplitude = 0.0;  ///< sine: A [rad]
  double frequency = 0.0;  ///< sine: f [Hz]
  double phase = 0.0;      ///< sine: φ [rad]

  static ReferenceTerm constant(double v);
  static ReferenceTerm step(double t_e, double J);
  static ReferenceTerm ramp(double t0, double slope, double t_end = 1e300);
  static ReferenceTerm sine(double A, double f, double phase = 0.0, double t0 = 0.0);
};

/// A table of samples, t strictly increasing, one value column per joint (CSV reference).
struct ReferenceTable {
  std::vector<double> t;                     ///< [m] sample times [s]
  std::vector<std::vector<double>> columns;  ///< [k][m] joint values [rad]
  std::string source;                        ///< file it came from (for messages and docs)
};

/// Reference of one joint: the sum of `terms`, or (when column ≥ 0) column `column` of the table.
struct JointReference {
  std::vector<ReferenceTerm> terms;
  int column = -1;
};

/// The reference of a k-joint run.
class ReferenceTrajectory {
 public:
  ReferenceTrajectory() = default;
  /// Sum-of-terms references, one per joint.
  explicit ReferenceTrajectory(std::vector<JointReference> joints,
                               std::shared_ptr<const ReferenceTable> table = nullptr);
  /// All joints held at 0.
  static ReferenceTrajectory zero(int k);
  /// Every joint held at q_d [k] (q̇_d = 0).
  static ReferenceTrajectory held(const Eigen::VectorXd& q_d);
  /// Joint i follows column i of the table.
  static ReferenceTrajectory from_table(std::shared_ptr<const ReferenceTable> table);

  int k() const { return static_cast<int>(joints_.size()); }
  const std::vector<JointReference>& joints() const { return joints_; }
  const ReferenceTable* table() const { return table_.get(); }

  /// q_d, q̇_d for the sample interval n at time t (t_n ≤ t ≤ t_{n+1}); sample period T.
  /// Steps count from their sample index: a step at t_e is active iff n ≥ round(t_e / T).
  /// Ramps, sines and tables are evaluated at t (so a discrete controller, which calls this
  /// with t = n T, sees them analytically at t_n; a continuous one at every RK stage).
  /// Table: linear interpolation, q̇_d = slope of the segment containing t (right-continuous),
  /// ends held constant with q̇_d = 0. No allocation.
  void evaluate(long n, double t, double T, Reference& out) const;
  /// A copy for sample period T with the steps of each joint in a sorted schedule (sample
  /// index, running sum), so evaluate() at that T finds the active steps by binary search
  /// instead of visiting every step term (the soak has ~100 per joint). Same values as this
  /// trajectory; allocates (call before a run's loop).
  ReferenceTrajectory sampled(double T) const;
  /// Sample form of docs/method.md §6: evaluate(n, n T, T).
  void at_sample(long n, double T, Reference& out) const { evaluate(n, static_cast<double>(n) * T, T, out); }

  /// Time of the earliest step term of any joint (the default event of the metrics); < 0 if none.
  double first_step_time() const;
  /// [k] sum of the step sizes of each joint whose sample index equals round(t_e / T).
  Eigen::VectorXd jump_at(double t_e, double T) const;

 private:
  /// evaluate(); with step_count [k] (the number of steps already active per joint, from the
  /// previous call) the active steps are found by walking from there instead of by binary search.
  void evaluate_with(long n, double t, double T, Reference& out, std::size_t* step_count) const;
  /// Terms of one joint for the period of sampled(): the steps as sample indices (ascending)
  /// with running sums, and the other terms.
  struct StepSchedule {
    std::vector<ReferenceTerm> smooth;  ///< every term that is not a step
    std::vector<long> sample;   ///< [s] n_e of each step, ascending
    std::vector<double> level;  ///< [s] sum of the sizes of steps 0..i
  };
  std::vector<JointReference> joints_;
  std::shared_ptr<const ReferenceTable> table_;
  std::vector<StepSchedule> schedules_;  ///< [k] set by sampled(); empty: steps evaluated term by term
  double schedule_T_ = 0.0;              ///< T of schedules_
  friend class ReferenceSampler;         // shares table_
};

/// The sampled reference of the discrete loop, walked sample by sample (n = 0, 1, 2, … at
/// period T): the values of `ref.at_sample(n, T)` to round-off, without a sin/cos per sine and
/// sample. A sine's phasor (cos, sin of its argument ψ_n = 2πf(nT − t_0) + φ) is turned by the
/// fixed angle 2πfT from one sample to the next (ψ_{n+1} = ψ_n + 2πfT, a 2×2 rotation), and set
/// again from sin/cos of ψ_n every kAnchor samples, after a jump in n and at the sine's start.
/// The active steps are counted on from the previous sample (no binary search).
/// The recurrence adds less than 1e-13 A to the error of ψ_n formed directly, which is itself
/// ≈ ulp(ψ_n) (5e-12 rad for a 7 Hz sine at t = 400 s); tests against long double. Steps,
/// ramps, constants and tables come from `ref.sampled(T)`. In the soak this saves ≈ 1 600 of
/// the ≈ 32 000 instructions of a sample (twelve sin/cos of large arguments).
/// Allocates in the constructor only.
class ReferenceSampler {
 public:
  static constexpr long kAnchor = 1024;  ///< samples between two direct evaluations of a sine
  ReferenceSampler(const ReferenceTrajectory& ref, double T);
  /// q_d, q̇_d at sample n (t_n = n T); any n, cheapest for n = previous + 1.
  void at_sample(long n, Reference& out);

 private:
  /// One sine term A sin(ψ) of joint `joint`, ω = 2πf, with its phasor at sample `n`.
  struct Sine {
    int joint = 0;
    ReferenceTerm term;         ///< the sine term (A, t_0, φ)
    double w = 0.0;             ///< ω = 2πf
    double before = 0.0;        ///< A sin φ, the value held before t_0
    double c1 = 1.0, s1 = 0.0;  ///< cos, sin of ω T (the turn per sample)
    double c = 1.0, s = 0.0;    ///< cos ψ_n, sin ψ_n
    long n = -1;                ///< sample of (c, s); −1: none (before t_0 or not yet evaluated)
  };
  ReferenceTrajectory rest_;  ///< the reference without its sines, sampled at T
  std::vector<std::size_t> step_count_;  ///< [k] steps of rest_ active at the last sample, per joint
  std::vector<Sine> sines_;
  double T_;
};

/// Sample index of an event time: n_e = round(t_e / T) (docs/method.md §6).
long event_sample(double t_e, double T);

}  // namespace psmc
