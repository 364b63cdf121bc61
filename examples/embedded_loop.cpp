// An embedded control loop: the controller at 1 kHz in its own thread, woken by
// clock_nanosleep on absolute deadlines (CLOCK_MONOTONIC), under SCHED_FIFO where the process
// may use it (a clear fallback to the normal scheduler otherwise), memory locked where
// permitted. It reports the period jitter and the worst-case update() time over the run.
//
// The robot's I/O is stood in for by a flexible-joint plant of the core library (eq. 3–5,
// psmc/dynamics/flexible_joint.hpp) advanced by RK4 after each sample; on a real arm that is
// where the drivers are read and written. Only update() is timed.
//
// Usage: embedded_loop [seconds = 2] [URDF ACTUATORS GAINS]   (docs/controllers.md, "Real-time contract")
//   without a robot: the built-in compact4 with the paper's gains; with one: its URDF, its
//   actuator file and the gains `psmc tune --out GAINS` designed for it (a robot loads designed
//   gains as parameters: the design is offline, docs/gain_design.md).
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/controller_params.hpp"
#include "psmc/io/robot_files.hpp"

namespace {

constexpr long kNanosPerSecond = 1000000000L;

long to_ns(const timespec& t) { return t.tv_sec * kNanosPerSecond + t.tv_nsec; }

timespec from_ns(long ns) { return {static_cast<time_t>(ns / kNanosPerSecond), ns % kNanosPerSecond}; }

long now_ns() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return to_ns(t);
}

// What the loop measured; written by the loop thread, read after join.
struct LoopReport {
  std::vector<long> period_ns;  // wake-to-wake periods
  std::vector<long> update_ns;  // update() durations
  const char* policy = "SCHED_OTHER";
  std::uint32_t faults = 0;
  long period_mismatches = 0;
  double q_error = 0.0;  // max |q_d − q| at the end [rad]
};

// The stand-in for the robot: x = [q; θ; q̇; θ̇] advanced over T by RK4 with τ_m held.
struct StandInRobot {
  const psmc::Model& model;
  psmc::Data data;
  Eigen::VectorXd x, k1, k2, k3, k4, y, tau_ext;
  explicit StandInRobot(const psmc::Model& m)
      : model(m), data(m), x(Eigen::VectorXd::Zero(4 * m.k)), k1(x), k2(x), k3(x), k4(x), y(x),
        tau_ext(Eigen::VectorXd::Zero(m.k)) {
    // start at rest at the static equilibrium of q = 0: θ₀ = q₀ + K_t⁻¹ g(q₀)
    const Eigen::VectorXd& g = psmc::gravity(model, data, x.head(m.k));
    x.segment(m.k, m.k) = (g.array() / model.K_t.array()).matrix();
  }
  void read(psmc::Sensors& s) const {
    const int k = model.k;
    s.q = x.segment(0, k), s.theta = x.segment(k, k), s.dq = x.segment(2 * k, k), s.dtheta = x.segment(3 * k, k);
  }
  void advance(const Eigen::VectorXd& tau_m, double T) {
    const int m = 4;  // RK4 sub-steps per sample
    const double h = T / m;
    for (int i = 0; i < m; ++i) {
      psmc::flexible_joint_derivative(model, data, x, tau_m, tau_ext, k1);
      y = x + 0.5 * h * k1;
      psmc::flexible_joint_derivative(model, data, y, tau_m, tau_ext, k2);
      y = x + 0.5 * h * k2;
      psmc::flexible_joint_derivative(model, data, y, tau_m, tau_ext, k3);
      y = x + h * k3;
      psmc::flexible_joint_derivative(model, data, y, tau_m, tau_ext, k4);
      x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
};

// The loop body: everything allocated before the first deadline.
void control_loop(const psmc::Model& model, psmc::Controller& ctrl, double seconds, LoopReport& rep) {
  const double T = ctrl.period();
  const long T_ns = static_cast<long>(T * kNanosPerSecond + 0.5);
  const long N = static_cast<long>(seconds / T + 0.5);
  StandInRobot robot(model);
  psmc::Sensors s(model.k);
  psmc::Reference r(model.k);
  psmc::Command cmd(model.k);
  r.q_d.setConstant(0.2);  // a 0.2 rad step on every joint
  rep.period_ns.assign(static_cast<std::size_t>(N), 0);
  rep.update_ns.assign(static_cast<std::size_t>(N), 0);
  robot.read(s);
  ctrl.reset(s);
  long deadline = now_ns() + T_ns;
  long last_wake = 0;
  for (long n = 0; n < N; ++n) {
    const timespec ts = from_ns(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const long wake = now_ns();
    const double period = n == 0 ? T : static_cast<double>(wake - last_wake) / kNanosPerSecond;
    if (n > 0) rep.period_ns[static_cast<std::size_t>(n)] = wake - last_wake;
    last_wake = wake;
    robot.read(s);
    const long t0 = now_ns();
    ctrl.update(static_cast<double>(n) * T, period, s, r, cmd);
    rep.update_ns[static_cast<std::size_t>(n)] = now_ns() - t0;
    robot.advance(cmd.tau_m, T);
    deadline += T_ns;
    // an overrun: start again from now instead of bursting to catch up
    if (deadline < now_ns()) deadline = now_ns() + T_ns;
  }
  rep.period_ns.erase(rep.period_ns.begin());  // no period before the first wake
  rep.faults = ctrl.faults();
  rep.period_mismatches = ctrl.period_mismatches();
  rep.q_error = (r.q_d - robot.x.head(model.k)).lpNorm<Eigen::Infinity>();
}

// The p-quantile of v in microseconds.
double percentile_us(std::vector<long> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : static_cast<double>(v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))]) / 1e3;
}

// The robot and its gains: compact4 with the paper's, or a URDF, an actuator file and the
// `controller:` block of a `psmc tune --out` file.
struct Setup {
  psmc::Model model;
  psmc::ControllerParams params;
};

Setup load_setup(int argc, char** argv) {
  if (argc <= 2) {
    Setup s{psmc::io::load_default_robot(), {}};
    s.params = psmc::paper_params(s.model);  // T = 1 ms
    return s;
  }
  Setup s{psmc::io::load_robot(argv[2], argv[3]), {}};
  const psmc::io::YamlCursor file = psmc::io::load_yaml_file(argv[4]);
  psmc::ControllerParams base;
  base.Gamma = s.model.Gamma;
  s.params = psmc::io::parse_controller_params(file["controller"], s.model, base);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 2.0;
  if (!(seconds > 0.0 && seconds <= 3600.0) || (argc != 2 && argc != 5 && argc != 1)) {
    std::fprintf(stderr, "usage: embedded_loop [seconds in (0, 3600]] [URDF ACTUATORS GAINS.yaml]\n");
    return 2;
  }
  Setup setup;
  try {
    setup = load_setup(argc, argv);
  } catch (const psmc::Error& e) {
    std::fprintf(stderr, "embedded_loop: %s\n", e.what());
    return 2;
  }
  const psmc::Model& model = setup.model;
  const psmc::ControllerParams& params = setup.params;
  auto ctrl = psmc::make_controller(model, params);  // configure: may throw, allocates

  // lock the memory where permitted (no page faults in the loop)
  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  LoopReport rep;
  std::thread loop([&] {
    sched_param sp{};
    sp.sched_priority = 80;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0) rep.policy = "SCHED_FIFO 80";
    control_loop(model, *ctrl, seconds, rep);
  });
  loop.join();

  const double T_us = params.T * 1e6;
  const long T_ns = static_cast<long>(params.T * 1e9 + 0.5);
  long worst_jitter = 0;
  for (const long p : rep.period_ns) worst_jitter = std::max(worst_jitter, std::labs(p - T_ns));
  std::printf("embedded loop: %zu samples at T = %.0f us, %s%s, memory %s\n", rep.update_ns.size(), T_us, rep.policy,
              std::strcmp(rep.policy, "SCHED_OTHER") == 0 ? " (SCHED_FIFO not permitted: the normal scheduler)" : "",
              locked ? "locked" : "not locked (mlockall not permitted)");
  std::printf("period [us]: median %.1f, p99 %.1f, max %.1f; worst |period - T| %.1f us\n",
              percentile_us(rep.period_ns, 0.5), percentile_us(rep.period_ns, 0.99), percentile_us(rep.period_ns, 1.0),
              static_cast<double>(worst_jitter) / 1e3);
  std::printf("update() [us]: median %.2f, p99 %.2f, p99.99 %.2f, worst %.2f (%s, k = %d)\n",
              percentile_us(rep.update_ns, 0.5), percentile_us(rep.update_ns, 0.99), percentile_us(rep.update_ns, 0.9999),
              percentile_us(rep.update_ns, 1.0), model.name.c_str(), model.k);
  std::printf("periods outside T (1 +- %.0f %%): %ld; faults 0x%x; max |q_d - q| at the end %.4f rad\n",
              100.0 * params.period_tolerance, rep.period_mismatches, rep.faults, rep.q_error);
  return rep.faults == psmc::kFaultNone ? 0 : 1;
}
