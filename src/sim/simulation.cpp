// The sampled closed loop (docs/method.md §6): the loop, its health and its recorders.
#include "psmc/sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "psmc/control/controller_forms.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/errors.hpp"
#include "psmc/sim/closed_loop.hpp"
#include "psmc/sim/integrators.hpp"
#include "run_book.hpp"

namespace psmc {

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::ok: return "ok";
    case RunStatus::faulted: return "faulted";
    case RunStatus::diverged: return "diverged";
  }
  return "unknown";
}

Eigen::VectorXd equilibrium_state(const Model& model, const VecRef& q0) {
  const int k = model.k;
  Data data(model);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4 * k);
  x.segment(0, k) = q0;
  // θ0 = q0 + K_t⁻¹ g(q0)   (eq. 6 with q̄ = q0)
  static_motor_position(model, data, q0, x.segment(k, k));
  return x;
}

int diverged_entry(const Model& model, const DivergenceLimits& lim, const VecRef& x) {
  const int k = model.k;
  for (int i = 0; i < k; ++i) {
    // q_i, θ_i within the range + margin; q̇_i, θ̇_i within max_speed (NaN fails every test)
    const double lo = model.q_min[i] - lim.range_margin, hi = model.q_max[i] + lim.range_margin;
    if (!(x[i] >= lo && x[i] <= hi)) return i;
    if (!(x[k + i] >= lo && x[k + i] <= hi)) return k + i;
    if (!(std::abs(x[2 * k + i]) <= lim.max_speed)) return 2 * k + i;
    if (!(std::abs(x[3 * k + i]) <= lim.max_speed)) return 3 * k + i;
  }
  return -1;
}

Simulator::Simulator(const Model& model, const SimOptions& opt)
    : model_(&model), opt_(opt), plant_(make_plant(model, opt.plant)), sensors_(model.k, opt.sensors) {
  if (!(opt.duration >= 0.0)) throw InputError("", "duration", "must be >= 0");
  if (opt.log_every < 1) throw InputError("", "output.every", "must be >= 1");
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

namespace {

// "q3 = 4.52 rad outside [-3.14, 3.14] +- 1 rad" for entry e of x [4k] with value v.
std::string describe_divergence(const Model& model, const DivergenceLimits& lim, int e, double v) {
  const int k = model.k;
  static const char* names[4] = {"q", "theta", "dq", "dtheta"};
  const int j = e % k;
  char buf[160];
  if (!std::isfinite(v))
    std::snprintf(buf, sizeof buf, "%s%d = %g (non-finite plant state)", names[e / k], j + 1, v);
  else if (e < 2 * k)
    std::snprintf(buf, sizeof buf, "%s%d = %.6g rad outside [%.6g, %.6g] +- %g rad (joint range + range_margin)",
                  names[e / k], j + 1, v, model.q_min[j], model.q_max[j], lim.range_margin);
  else
    std::snprintf(buf, sizeof buf, "%s%d = %.6g rad/s beyond max_speed %g rad/s", names[e / k], j + 1, v, lim.max_speed);
  return buf;
}

}  // namespace

namespace detail {

RunBook::RunBook(const Model& plant, const SimOptions& opt, const std::vector<Recorder*>& extra, const RunLayout& layout,
                 std::string name)
    : model_(plant), opt_(opt), log_(plant, opt.log_every), tau_m_applied_(Eigen::VectorXd::Zero(plant.k)) {
  res_.controller = std::move(name);
  res_.trace.T = layout.T;
  res_.log.k = layout.k;
  if (opt.keep_log) recorders_.push_back(&log_);
  if (opt.keep_trace) recorders_.push_back(&trace_);
  recorders_.insert(recorders_.end(), opt.recorders.begin(), opt.recorders.end());
  recorders_.insert(recorders_.end(), extra.begin(), extra.end());
  for (Recorder* rec : recorders_) rec->begin(layout);
}

void RunBook::record(long n, double t, const Eigen::VectorXd& x, const Reference& r, const Command& c,
                     std::uint32_t faults) {
  const int k = model_.k;
  const auto q = x.segment(0, k), dq = x.segment(2 * k, k);
  // the first sample whose update latched a fault, the first diverged plant state
  RunHealth& h = res_.run_health;
  if (faults != 0 && !h.fault_sample) {
    h.fault_sample = n;
    h.fault_time_s = t;
  }
  if (!h.divergence_sample) {
    const int e = diverged_entry(model_, opt_.divergence, x);
    if (e >= 0) {
      h.divergence_sample = n;
      h.divergence_time_s = t;
      diverged_at_ = e;
      diverged_value_ = x[e];
    }
  }
  h.samples_run = n + 1;
  res_.nr_iterations_max = std::max(res_.nr_iterations_max, c.nr_iterations);
  if (!(r.q_d.allFinite() && q.allFinite() && dq.allFinite() && c.tau_m.allFinite())) {
    ++res_.non_finite_samples;
    if (first_non_finite_ < 0) first_non_finite_ = n;
  }
  // τ_m as the actuator applies it at this state (the plant's limits, at the sample time)
  apply_motor_limits(model_, x.segment(3 * k, k), c.tau_m, tau_m_applied_);
  const SampleRecord sample{n, t, x, r, c, tau_m_applied_, faults, h.divergence_sample.has_value()};
  for (Recorder* rec : recorders_) rec->record(sample);
}

SimResult RunBook::finish(const Eigen::VectorXd& x_final, std::uint32_t faults, double wall_time_s,
                          long integrator_steps) {
  SimResult res = std::move(res_);
  res.wall_time_s = wall_time_s;
  if (opt_.keep_log) res.log = std::move(log_.log());
  if (opt_.keep_trace) res.trace = std::move(trace_.trace());
  res.x_final = x_final;
  res.faults = faults;
  res.integrator_steps = integrator_steps;
  RunHealth& health = res.run_health;
  // a non-finite τ_m or q_d (the plant state was checked above) is a divergence too
  if (!health.divergence_sample && first_non_finite_ >= 0) {
    health.divergence_sample = first_non_finite_;
    health.divergence_time_s = static_cast<double>(*health.divergence_sample) * res.trace.T;
    health.divergence = "a non-finite reference or motor torque";
  } else if (health.divergence_sample) {
    health.divergence = describe_divergence(model_, opt_.divergence, diverged_at_, diverged_value_);
  }
  health.status = health.divergence_sample ? RunStatus::diverged
                  : res.faults != 0        ? RunStatus::faulted
                                           : RunStatus::ok;
  return res;
}

}  // namespace detail

SimResult Simulator::run(Controller& controller, const ReferenceTrajectory& ref_in, const VecRef& x0,
                         const std::vector<Recorder*>& extra) {
  const Model& model = *model_;
  Plant& plant = *plant_;
  const int k = model.k;
  if (controller.k() != k) throw InputError("", "controller", "controller has " + std::to_string(controller.k()) +
                                                                 " joints, the model " + std::to_string(k));
  if (ref_in.k() != k)
    throw InputError("", "reference",
                     "expected " + std::to_string(k) + " joint references, got " + std::to_string(ref_in.k()));
  if (x0.size() != 4 * k) throw InputError("", "initial", "state must have 4k = " + std::to_string(4 * k) + " entries");
  // the one sample period of the run: the controller's
  const double T = controller.period();
  if (!(T > 0.0) || !std::isfinite(T)) throw InputError("", "T", "the sample period must be > 0");
  // the continuous form with states is integrated with the plant; a stateless one is sampled
  ContinuousForm* form = continuous_form(controller);
  const int nz = form ? form->state_size() : 0;
  if (nz > 0 && !opt_.sensors.ideal())
    throw InputError("", "sensors", "the continuous-form controller runs with ideal sensors; remove the sensor models");
  if (nz > 0 && opt_.plant.kind != PlantKind::own)
    throw InputError("", "plant", "the MuJoCo plant runs discrete-time controllers only; use form: discrete or plant: own");

  // every buffer of the loop, allocated here
  const long N = std::lround(opt_.duration / T);
  const RunLayout layout{k, T, N};
  detail::RunBook book(model, opt_, extra, layout, controller.name());
  SimResult& res = book.result();
  // the reference with its steps in a schedule for this T, for the continuous loop's stage times;
  // the discrete loop walks it sample by sample (steps counted on, sines turned by a rotation)
  const ReferenceTrajectory ref = ref_in.sampled(T);
  ReferenceSampler sampler(ref_in, T);
  LoopSignals io(k);
  Eigen::VectorXd x = x0;
  const Integrator method = opt_.plant.integrator.method;
  const long steps0 = plant.integrator_steps();
  // the continuous loop's integrator over y = [x; z] (the plant's own integrates x alone)
  Eigen::VectorXd y = Eigen::VectorXd::Zero(4 * k + nz);
  Eigen::VectorXd dz = Eigen::VectorXd::Zero(nz);
  detail::Rk4 rk4;
  detail::Dopri5 dp;
  dp.abs_tol = opt_.plant.integrator.abs_tol;
  dp.rel_tol = opt_.plant.integrator.rel_tol;
  if (nz > 0) rk4.resize(4 * k + nz);
  LoopSignals io_stage(k);

  const auto start = std::chrono::steady_clock::now();
  sensors_.reset();
  if (nz == 0) {
    // discrete controller: one update per sample, τ_m held by the plant
    for (long n = 0; n <= N; ++n) {
      const double t = static_cast<double>(n) * T;
      sensors_.measure(x, io.s);
      if (n == 0) controller.reset(io.s);
      sampler.at_sample(n, io.r);
      control_sample(controller, t, T, io);
      book.record(n, t, x, io.r, io.cmd, controller.faults());
      if (opt_.stop && opt_.stop->load(std::memory_order_relaxed)) {
        res.run_health.interrupted = n < N;
        break;
      }
      if (n < N) hold_sample(plant, t, T, io, x);
    }
  } else {
    // continuous controller: y = [x; z], controller evaluated at every stage
    y.head(4 * k) = x0;
    SensorModel::ideal(x0, io.s);
    controller.reset(io.s);
    form->initial_state(y.tail(nz));
    long n_cur = 0;
    auto f = [&](double t, const detail::ConstVec& yy, detail::MutVec dy) {
      ref.evaluate(n_cur, t, T, io_stage.r);
      loop_field(*form, plant, t, yy, io_stage, dy);
    };
    const int m = plant.substeps(T);
    for (long n = 0; n <= N; ++n) {
      const double t = static_cast<double>(n) * T;
      n_cur = n;
      x = y.head(4 * k);
      // the sample's output: the controller at (t_n, x, z)
      ref.evaluate(n, t, T, io.r);
      continuous_output(*form, t, y, io, dz);
      book.record(n, t, x, io.r, io.cmd, controller.faults());
      if (n == N) break;
      if (opt_.stop && opt_.stop->load(std::memory_order_relaxed)) {
        res.run_health.interrupted = true;
        break;
      }
      if (method == Integrator::rk4) rk4.interval(f, t, T, m, y);
      else dp.interval(f, t, T, y);
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const long steps = method != Integrator::dopri5 ? 0 : nz > 0 ? dp.steps : plant.integrator_steps() - steps0;
  return book.finish(x, controller.faults(), wall, steps);
}

}  // namespace psmc
