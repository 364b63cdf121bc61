// Pure-data helpers of the robot Model (no dynamics): the poses sampled over its joint ranges.
#include "psmc/model/model.hpp"

#include <random>

namespace psmc {

void for_each_sampled_pose(const Model& model, int samples, const std::function<void(const Eigen::VectorXd&)>& f) {
  Eigen::VectorXd q(model.k);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int n = 0;
  // centre and every corner of the range box (up to 2^10), then pseudo-random samples
  f(0.5 * (model.q_min + model.q_max));
  ++n;
  if (model.k <= 10) {
    for (long c = 0; c < (1L << model.k); ++c, ++n) {
      for (int i = 0; i < model.k; ++i) q[i] = (c >> i) & 1 ? model.q_max[i] : model.q_min[i];
      f(q);
    }
  }
  for (; n < samples; ++n) {
    for (int i = 0; i < model.k; ++i) q[i] = model.q_min[i] + u(rng) * (model.q_max[i] - model.q_min[i]);
    f(q);
  }
}

}  // namespace psmc
