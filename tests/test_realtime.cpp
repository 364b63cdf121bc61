// The real-time contract of the controllers (docs/controllers.md, "Real-time contract"), checked
// with a real allocator hook (tests/support/allocation_counter.hpp) besides Eigen's guard: reset() and update() make no heap call at all — no malloc and no free, whether from
// Eigen, std::string, std::function or a container — on the healthy path, the safe state, a
// size or period fault and a gain change taken at a sample boundary.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/control/controller_forms.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/rigid_body.hpp"
#include "psmc/io/robot_files.hpp"
#include "support/allocation_counter.hpp"

using namespace psmc;
using Kind = ControllerParams::Kind;
using Form = ControllerParams::Form;

namespace {

// The paper's gains on compact4; generic ones on a 7-joint arm (stability does not matter here).
ControllerParams gains_for(const Model& m, Kind kind, Form form) {
  ControllerParams p;
  p.kind = kind;
  p.form = form;
  const int k = m.k;
  p.K_P = Eigen::VectorXd::Constant(k, 100.0);
  p.K_D = Eigen::VectorXd::Constant(k, 20.0);
  p.K_I = Eigen::VectorXd::Constant(k, kind == Kind::pd ? 5.0 : 0.0);
  p.D_a = Eigen::VectorXd::Constant(k, 5.0);
  p.lambda = Eigen::VectorXd::Constant(k, 0.1);
  p.Gamma = m.Gamma;
  return p;
}

// Sensors at a static equilibrium near q plus a small motion (allocates: call before counting).
Sensors near_equilibrium(const Model& m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sensors s(m.k);
  Data d(m);
  for (int i = 0; i < m.k; ++i) s.q[i] = 0.5 * u(rng);
  gravity(m, d, s.q);
  s.theta = s.q + (d.g.array() / m.K_t.array()).matrix();
  for (int i = 0; i < m.k; ++i) s.dtheta[i] = 0.2 * u(rng), s.dq[i] = 0.2 * u(rng);
  return s;
}

const std::vector<Model>& robots() {
  static const std::vector<Model> r = {io::load_default_robot(),
                                       io::load_robot(PSMC_SOURCE_DIR "/models/sea7.urdf", PSMC_SOURCE_DIR "/models/sea7.yaml")};
  return r;
}

}  // namespace

TEST(AllocationCounter, SeesEveryKindOfHeapCall) {
  // the hook must be live, or the tests below prove nothing
  if (!test::heap_calls_counted()) GTEST_SKIP() << "no allocator hook under a sanitizer";
  test::start_counting_heap_calls();
  { std::string s(200, 'x'); }
  const long after_string = test::stop_counting_heap_calls().allocations;
  EXPECT_GE(after_string, 1);
  test::start_counting_heap_calls();
  {
    std::vector<double> big(64, 1.0);
    std::function<double()> f = [big] { return big[3]; };  // a capture too large for the small buffer
    EXPECT_EQ(f(), 1.0);
  }
  const test::HeapCalls fn = test::stop_counting_heap_calls();
  EXPECT_GE(fn.allocations, 2);
  EXPECT_EQ(fn.frees, fn.allocations);
  test::start_counting_heap_calls();
  { Eigen::VectorXd v = Eigen::VectorXd::Zero(100); }
  const test::HeapCalls eig = test::stop_counting_heap_calls();
  EXPECT_EQ(eig.allocations, 1);
  EXPECT_EQ(eig.frees, 1);
  test::start_counting_heap_calls();
  test::start_counting_heap_calls();  // restarting clears
  EXPECT_EQ(test::stop_counting_heap_calls().total(), 0);
}

TEST(RealTime, ResetAndUpdateMakeNoHeapCall) {
  // under a sanitizer the counts stay zero, the paths below still run (and are checked by ASan)
  struct Case {
    Kind kind;
    Form form;
    bool passive = false;  // the passive torque loop instead of eq. (31)
  };
  const Case cases[] = {{Kind::psmc, Form::discrete}, {Kind::pd, Form::discrete}, {Kind::tomei, Form::discrete},
                        {Kind::psmc, Form::continuous}, {Kind::pd, Form::continuous},
                        {Kind::psmc, Form::discrete, true}, {Kind::psmc, Form::continuous, true}};
  for (const Model& m : robots()) {
    for (const Case& cs : cases) {
      SCOPED_TRACE(m.name + " " + std::to_string(static_cast<int>(cs.kind)) + "/" + std::to_string(static_cast<int>(cs.form)) +
                   (cs.passive ? " passive" : ""));
      ControllerParams p = gains_for(m, cs.kind, cs.form);
      if (cs.passive) p.torque_loop = ControllerParams::TorqueLoop::passive;
      auto c = make_controller(m, p);
      ContinuousForm* form = continuous_form(*c);
      // everything the loop touches, prepared before counting
      std::mt19937_64 rng(5);
      std::vector<Sensors> seq;
      for (int n = 0; n < 300; ++n) seq.push_back(near_equilibrium(m, rng));
      Sensors bad = seq[0];
      bad.q[0] = std::numeric_limits<double>::quiet_NaN();
      const Sensors short_sensors(m.k - 1);
      Reference r(m.k);
      r.q_d.setConstant(0.2);
      Command out(m.k);
      Eigen::VectorXd z = Eigen::VectorXd::Zero(continuous_state_size(*c)), dz = z;
      ControllerGains g2 = gains_of(p);
      g2.K_P *= 1.5;
      g2.lambda *= 0.5;
      const double T = c->period();
      auto sample = [&](long n, double period, const Sensors& s) {
        if (form)
          form->evaluate(static_cast<double>(n) * T, s, r, z, dz, out);
        else
          c->update(static_cast<double>(n) * T, period, s, r, out);
      };

      test::start_counting_heap_calls();
      c->reset(seq[0]);
      for (int n = 1; n < 150; ++n) sample(n, T, seq[static_cast<std::size_t>(n)]);
      test::HeapCalls calls = test::stop_counting_heap_calls();
      // staging validates and allocates, by design outside the loop; the continuous form takes
      // staged gains at reset() only (not inside an integrator interval)
      if (!form) {
        ASSERT_TRUE(c->set_gains(g2));
      }
      test::start_counting_heap_calls();
      for (int n = 150; n < 300; ++n) sample(n, n == 200 ? 1.5 * T : T, seq[static_cast<std::size_t>(n)]);
      const std::uint32_t healthy_faults = c->faults();
      const bool swapped = c->gains().K_P == g2.K_P;
      // the safe state, a size fault, a reset that takes newly staged gains
      sample(300, T, bad);
      const std::uint32_t nan_faults = c->faults();
      sample(301, T, short_sensors);
      const std::uint32_t size_faults = c->faults();
      calls.allocations += test::stop_counting_heap_calls().allocations;
      ASSERT_TRUE(c->set_gains(gains_of(p)));
      test::start_counting_heap_calls();
      c->reset(seq[0]);
      sample(1, T, seq[1]);
      const test::HeapCalls last = test::stop_counting_heap_calls();
      calls.allocations += last.allocations;
      calls.frees += last.frees;

      EXPECT_EQ(calls.allocations, 0);
      EXPECT_EQ(calls.frees, 0);
      // the paths counted were the ones meant
      EXPECT_EQ(healthy_faults, 0u);
      EXPECT_TRUE(form || swapped) << "the staged gains were not taken by update()";
      EXPECT_NE(nan_faults & (kFaultSensorNonFinite), 0u);
      EXPECT_NE(size_faults & kFaultSizeMismatch, 0u);
      EXPECT_EQ(c->faults(), 0u);
      EXPECT_TRUE(c->gains().K_P == p.K_P) << "reset() did not take the staged gains";
      if (!form) {
        EXPECT_EQ(c->period_mismatches(), 0);  // cleared by reset()
      }
    }
  }
}
