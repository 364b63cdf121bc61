// The sampled closed loop (docs/method.md §6) and its log.
#include "psmc/sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "psmc/control/controller_forms.hpp"
#include "psmc/errors.hpp"
#include "psmc/sim/mujoco_plant.hpp"

namespace psmc {

std::vector<std::string> log_columns(int k) {
  static const char* names[10] = {"qd", "q", "dq", "theta", "dtheta", "qbar", "p", "tau_r", "tau_t", "tau_m"};
  std::vector<std::string> cols{"t"};
  for (int i = 1; i <= k; ++i)
    for (const char* n : names) cols.push_back(std::string(n) + std::to_string(i));
  return cols;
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
    : model_(&model), opt_(opt), plant_(model, opt.integrator), sensors_(model.k, opt.sensors) {
  // substeps 0: chosen from the model's fastest mode (plant.hpp)
  opt_.integrator = resolve_integrator(model, opt.T, opt.integrator);
  if (!(opt.T > 0.0)) throw InputError("", "T", "the sample period must be > 0");
  if (!(opt.duration >= 0.0)) throw InputError("", "duration", "must be >= 0");
  if (opt.log_every < 1) throw InputError("", "output.every", "must be >= 1");
  if (opt_.integrator.substeps < 1) throw InputError("", "substeps", "must be >= 1");
  if (opt.plant == PlantKind::mujoco) {
    if (opt.integrator.method != Integrator::rk4)
      throw InputError("", "integrator", "the MuJoCo plant steps with MuJoCo's integrator at T / substeps; use rk4");
    mujoco_ = std::make_unique<MujocoPlant>(model, opt.T, opt_.integrator.substeps, opt.mujoco);
  }
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

void Simulator::set_external_torque(ExternalTorque f) {
  // only the plant in use holds it (a stateful hook is not duplicated)
  if (mujoco_) mujoco_->set_external_torque(std::move(f));
  else plant_.set_external_torque(std::move(f));
}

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

// Records sample n: the metrics, the trace row (keep_trace) and every log_every samples a log
// row (into the log, or handed to the sink).
struct Recorder {
  const Model& model;
  SimResult& res;
  const SimOptions& opt;
  MetricsAccumulator metrics;
  Eigen::VectorXd tau_t;  // [k] scratch
  std::vector<double> row;  // [1 + 10k] log row handed to the sink
  int diverged_at = -1;     // entry of x that diverged first (−1: none)
  double diverged_value = 0.0;

  void record(long n, double t, const Eigen::VectorXd& x, const Reference& r, const Command& c, std::uint32_t faults) {
    const int k = model.k;
    const auto q = x.segment(0, k), dq = x.segment(2 * k, k);
    // the first sample whose update latched a fault, the first diverged plant state
    RunHealth& h = res.metrics.health;
    if (faults != 0 && !h.fault_sample) {
      h.fault_sample = n;
      h.fault_time_s = t;
    }
    if (!h.divergence_sample) {
      const int e = diverged_entry(model, opt.divergence, x);
      if (e >= 0) {
        h.divergence_sample = n;
        h.divergence_time_s = t;
        diverged_at = e;
        diverged_value = x[e];
        metrics.diverge();
      }
    }
    h.samples_run = n + 1;
    metrics.add(r.q_d, q, dq, c.tau_m, c.nr_iterations);
    if (!(r.q_d.allFinite() && q.allFinite() && dq.allFinite() && c.tau_m.allFinite())) ++res.non_finite_samples;
    if (opt.keep_trace) {
      SampleTrace& tr = res.trace;
      tr.q_d.row(n) = r.q_d.transpose();
      tr.q.row(n) = q.transpose();
      tr.dq.row(n) = dq.transpose();
      tr.tau_m.row(n) = c.tau_m.transpose();
      tr.nr_iterations[static_cast<std::size_t>(n)] = c.nr_iterations;
    }
    if (n % opt.log_every != 0) return;
    // τ_t of the plant state (eq. 5)
    transmission_torque(model, q, x.segment(k, k), dq, x.segment(3 * k, k), tau_t);
    double* v0 = opt.log_sink ? row.data() : res.log.values.data() + (n / opt.log_every) * res.log.cols();
    v0[0] = t;
    for (int j = 0; j < k; ++j) {
      double* v = v0 + 1 + 10 * j;
      v[0] = r.q_d[j];
      v[1] = x[j];
      v[2] = x[2 * k + j];
      v[3] = x[k + j];
      v[4] = x[3 * k + j];
      v[5] = c.qbar.size() > j ? c.qbar[j] : 0.0;
      v[6] = c.p.size() > j ? c.p[j] : 0.0;
      v[7] = c.tau_r.size() > j ? c.tau_r[j] : 0.0;
      v[8] = tau_t[j];
      v[9] = c.tau_m[j];
    }
    if (opt.log_sink) opt.log_sink(v0, res.log.cols());
  }
};

}  // namespace

SimResult Simulator::run(Controller& controller, const ReferenceTrajectory& ref_in, const VecRef& x0,
                         const MetricsSpec& metrics) {
  const Model& model = *model_;
  const int k = model.k;
  if (controller.k() != k) throw InputError("", "controller", "controller has " + std::to_string(controller.k()) +
                                                                 " joints, the model " + std::to_string(k));
  if (ref_in.k() != k)
    throw InputError("", "reference",
                     "expected " + std::to_string(k) + " joint references, got " + std::to_string(ref_in.k()));
  if (x0.size() != 4 * k) throw InputError("", "initial", "state must have 4k = " + std::to_string(4 * k) + " entries");
  // the continuous form with states is integrated with the plant; a stateless one is sampled
  ContinuousForm* form = continuous_form(controller);
  const int nz = form ? form->state_size() : 0;
  if (nz > 0 && !opt_.sensors.ideal())
    throw InputError("", "sensors", "the continuous-form controller runs with ideal sensors; remove the sensor models");
  if (nz > 0 && mujoco_)
    throw InputError("", "plant", "the MuJoCo plant runs discrete-time controllers only; use form: discrete or plant: own");

  // every buffer of the loop, allocated here
  const double T = opt_.T;
  const long N = std::lround(opt_.duration / T);
  SimResult res;
  res.controller = controller.name();
  res.trace.T = T;
  res.trace.resize(opt_.keep_trace ? N + 1 : 0, k);
  res.log.k = k;
  res.log.rows = opt_.log_sink ? 0 : N / opt_.log_every + 1;
  res.log.values.assign(static_cast<std::size_t>(res.log.rows * res.log.cols()), 0.0);
  Recorder rec{model, res, opt_, MetricsAccumulator(metrics, T, k), Eigen::VectorXd::Zero(k),
               std::vector<double>(static_cast<std::size_t>(res.log.cols()), 0.0), -1, 0.0};
  // the reference with its steps in a schedule for this T, for the continuous loop's stage times;
  // the discrete loop walks it sample by sample (steps counted on, sines turned by a rotation)
  const ReferenceTrajectory ref = ref_in.sampled(T);
  ReferenceSampler sampler(ref_in, T);
  Sensors s(k);
  Reference r(k);
  Command cmd(k);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(4 * k + nz);
  y.head(4 * k) = x0;
  Eigen::VectorXd x = x0;
  detail::Rk4 rk4;
  rk4.resize(4 * k + nz);
  Eigen::VectorXd dz = Eigen::VectorXd::Zero(nz);
  Sensors s_stage(k);
  Reference r_stage(k);
  Command c_stage(k);
  const Integrator method = opt_.integrator.method;
  const int m = opt_.integrator.substeps;
  detail::Dopri5& dp = plant_.dopri5();
  dp.steps = 0;
  dp.rejected = 0;

  const auto start = std::chrono::steady_clock::now();
  sensors_.reset();
  if (nz == 0) {
    // discrete controller: one update per sample, τ_m held by the plant
    for (long n = 0; n <= N; ++n) {
      const double t = static_cast<double>(n) * T;
      sensors_.measure(x, s);
      if (n == 0) controller.reset(s);
      sampler.at_sample(n, r);
      controller.update(t, T, s, r, cmd);
      rec.record(n, t, x, r, cmd, controller.faults());
      if (opt_.stop && opt_.stop->load(std::memory_order_relaxed)) {
        res.metrics.health.interrupted = n < N;
        break;
      }
      if (n < N) {
        if (mujoco_) mujoco_->advance(t, T, cmd.tau_m, x);
        else plant_.advance(t, T, cmd.tau_m, x);
      }
    }
  } else {
    // continuous controller: y = [x; z], controller evaluated at every stage
    SensorModel::ideal(x0, s);
    controller.reset(s);
    form->initial_state(y.tail(nz));
    long n_cur = 0;
    auto f = [&](double t, const detail::ConstVec& yy, detail::MutVec dy) {
      SensorModel::ideal(yy.head(4 * k), s_stage);
      ref.evaluate(n_cur, t, T, r_stage);
      form->evaluate(t, s_stage, r_stage, yy.tail(nz), dy.tail(nz), c_stage);
      plant_.derivative(t, yy.head(4 * k), c_stage.tau_m, dy.head(4 * k));
    };
    for (long n = 0; n <= N; ++n) {
      const double t = static_cast<double>(n) * T;
      n_cur = n;
      x = y.head(4 * k);
      // the sample's output: the controller at (t_n, x, z)
      SensorModel::ideal(x, s);
      ref.evaluate(n, t, T, r);
      form->evaluate(t, s, r, y.tail(nz), dz, cmd);
      rec.record(n, t, x, r, cmd, controller.faults());
      if (n == N) break;
      if (opt_.stop && opt_.stop->load(std::memory_order_relaxed)) {
        res.metrics.health.interrupted = true;
        break;
      }
      if (method == Integrator::rk4) rk4.interval(f, t, T, m, y);
      else dp.interval(f, t, T, y);
    }
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  res.x_final = x;
  res.faults = controller.faults();
  res.integrator_steps = method == Integrator::dopri5 ? dp.steps : 0;
  RunHealth health = std::move(res.metrics.health);
  // a non-finite τ_m or q_d (the plant state was checked above) is a divergence too
  if (!health.divergence_sample && rec.metrics.divergence_sample() >= 0) {
    health.divergence_sample = rec.metrics.divergence_sample();
    health.divergence_time_s = static_cast<double>(*health.divergence_sample) * T;
    health.divergence = "a non-finite reference or motor torque";
  } else if (health.divergence_sample) {
    health.divergence = describe_divergence(model, opt_.divergence, rec.diverged_at, rec.diverged_value);
  }
  health.status = health.divergence_sample ? RunStatus::diverged
                  : res.faults != 0        ? RunStatus::faulted
                                           : RunStatus::ok;
  res.metrics = rec.metrics.result();
  res.metrics.health = std::move(health);
  res.metrics.wall_time_s = res.wall_time_s;
  res.metrics.faults = res.faults;
  res.metrics.non_finite_samples = res.non_finite_samples;
  res.nr_iterations_max = res.metrics.nr_iterations_max;
  return res;
}

}  // namespace psmc
