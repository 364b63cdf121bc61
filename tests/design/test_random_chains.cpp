// The gain design on 200 random chains (docs/gain_design.md, "Status and limits"): k = 2…8,
// K_t log-uniform in 50–5000, B in 0.005–2, T = 0.5, 1 or 2 ms. For each chain the design must
// meet every target (ρ < 1 at every pose, with every gain ×2 and ×0.5, dominant ζ ≥ 0.5), pass
// the independent check with analyze_stability at its worst pose and the range centre, and a
// simulated 0.1 rad step of every joint must settle without fault and overshoot ≤ 20 %.
// Its own binary, linked against the Release libraries (the checked -O1 build of psmc_tests
// made the 200 designs take an hour); each chain is one ctest case.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "design_checks.hpp"
#include "psmc/analysis/gain_design.hpp"
#include "random_chain.hpp"

namespace {

using namespace psmc;

class RandomChain : public ::testing::TestWithParam<int> {};

// Chain n of the 200: seed 1000 + n, k = 2 + seed mod 7, T from seed mod 3.
TEST_P(RandomChain, DesignMeetsEveryTargetAndEveryStepSettles) {
  const std::uint64_t seed = 1000u + static_cast<std::uint64_t>(GetParam());
  const int k = 2 + static_cast<int>(seed % 7);
  const double T = std::array<double, 3>{5e-4, 1e-3, 2e-3}[seed % 3];
  const Model m = test::random_chain(k, seed, test::ActuatorDraw::wide);
  // one design thread: ctest runs the chains side by side
  GainDesignOptions opt;
  opt.threads = 1;
  const GainDesign d = design_gains(m, T, opt);
  std::printf("%s at T = %g ms: %s, rho %.6f (x2 %.6f, x0.5 %.6f), min zeta %.3f, %.2f s\n", m.name.c_str(), T * 1e3,
              d.ok ? "ok" : "MISSED", d.spectral_radius, d.spectral_radius_high, d.spectral_radius_low, d.min_damping,
              d.seconds);
  for (const std::string& line : d.account) std::printf("  %s\n", line.c_str());
  std::fflush(stdout);
  ASSERT_TRUE(d.ok) << m.name << " at T = " << T;
  EXPECT_LT(d.spectral_radius, 1.0);
  EXPECT_LT(d.spectral_radius_high, 1.0);
  EXPECT_LT(d.spectral_radius_low, 1.0);
  EXPECT_GE(d.min_damping, 0.5);
  // the independent check at the worst pose and the range centre
  test::expect_claims(m, d, {d.worst_pose, d.poses.front()});
  const auto t0 = std::chrono::steady_clock::now();
  test::expect_step_settles(m, d);
  std::printf("steps of the %d joints: %.2f s\n", k, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

INSTANTIATE_TEST_SUITE_P(GainDesign, RandomChain, ::testing::Range(0, 200));

}  // namespace
