// A sketch of a ros2_control-style wrapper around psmc::Controller, written against the core
// library only (it does not build against ROS). The shape follows
// controller_interface::ControllerInterface: on_configure reads parameters and builds the
// controller (allocating, may fail), on_activate resets it from the current state, update(time,
// period) reads the state interfaces, runs one sample and writes the command interfaces, and
// never allocates. Gains arrive from a parameter callback (another thread) through set_gains.
//
// In ROS 2 the interfaces are hardware_interface::LoanedStateInterface / LoanedCommandInterface
// with get_value() / set_value(); here they are plain pointers into a fake hardware array, so the
// example runs a few samples as a self-test.
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/robot_files.hpp"

namespace example {

enum class CallbackReturn { SUCCESS, FAILURE, ERROR };
enum class ReturnType { OK, ERROR };

// Per joint: four state interfaces (link position q, motor position θ, their velocities) and
// one command interface (motor torque τ_m), as the hardware would export them.
struct JointInterfaces {
  const double *q, *theta, *dq, *dtheta;
  double* tau_m;
};

class PsmcJointController {
 public:
  // Parameters as ROS would hand them over (a name → value list map here).
  CallbackReturn on_configure(const psmc::Model& model, const std::map<std::string, std::vector<double>>& parameters,
                              std::vector<JointInterfaces> joints) {
    if (static_cast<int>(joints.size()) != model.k) return CallbackReturn::ERROR;
    try {
      psmc::ControllerParams p = psmc::paper_params(model);
      for (const auto& [name, values] : parameters) {
        Eigen::VectorXd* v = name == "K_P" ? &p.K_P : name == "K_D" ? &p.K_D : name == "lambda" ? &p.lambda : nullptr;
        if (!v) {
          std::fprintf(stderr, "psmc controller: unknown parameter %s\n", name.c_str());
          return CallbackReturn::FAILURE;
        }
        *v = Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
      }
      controller_ = psmc::make_controller(model, p);  // validates, designs the torque loop, allocates
    } catch (const psmc::Error& e) {
      std::fprintf(stderr, "psmc controller: %s\n", e.what());
      return CallbackReturn::FAILURE;
    }
    joints_ = std::move(joints);
    sensors_ = psmc::Sensors(model.k);
    reference_ = psmc::Reference(model.k);
    command_ = psmc::Command(model.k);
    return CallbackReturn::SUCCESS;
  }

  // Holds the current link position as the reference and resets the controller's state.
  CallbackReturn on_activate() {
    read_state();
    reference_.q_d = sensors_.q;
    reference_.dq_d.setZero();
    controller_->reset(sensors_);
    return controller_->faults() == psmc::kFaultNone ? CallbackReturn::SUCCESS : CallbackReturn::ERROR;
  }

  // One sample: no allocation, no exception, no lock.
  ReturnType update(double time, double period) noexcept {
    read_state();
    controller_->update(time, period, sensors_, reference_, command_);
    for (std::size_t i = 0; i < joints_.size(); ++i) *joints_[i].tau_m = command_.tau_m[static_cast<Eigen::Index>(i)];
    return command_.faults == psmc::kFaultNone ? ReturnType::OK : ReturnType::ERROR;
  }

  // The parameter callback (not real-time): new gains are validated here and taken by the next update().
  bool on_gains(const psmc::ControllerGains& g) {
    try {
      return controller_->set_gains(g);
    } catch (const psmc::Error& e) {
      std::fprintf(stderr, "psmc controller: gains refused: %s\n", e.what());
      return false;
    }
  }

  // A new set point (from a topic callback in ROS; a realtime buffer there, a plain copy here).
  void set_reference(const Eigen::VectorXd& q_d) { reference_.q_d = q_d; }
  const psmc::Controller& controller() const { return *controller_; }

 private:
  void read_state() noexcept {
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      const auto j = static_cast<Eigen::Index>(i);
      sensors_.q[j] = *joints_[i].q, sensors_.theta[j] = *joints_[i].theta;
      sensors_.dq[j] = *joints_[i].dq, sensors_.dtheta[j] = *joints_[i].dtheta;
    }
  }

  std::unique_ptr<psmc::Controller> controller_;
  std::vector<JointInterfaces> joints_;
  psmc::Sensors sensors_;
  psmc::Reference reference_;
  psmc::Command command_;
};

}  // namespace example

int main() {
  using example::CallbackReturn;
  const psmc::Model model = psmc::io::load_default_robot();
  // fake hardware: per joint q, θ, q̇, θ̇ (at rest, θ = q = 0) and τ_m
  std::vector<double> state(4 * static_cast<std::size_t>(model.k), 0.0), tau(static_cast<std::size_t>(model.k), 0.0);
  std::vector<example::JointInterfaces> joints;
  for (std::size_t i = 0; i < static_cast<std::size_t>(model.k); ++i)
    joints.push_back({&state[4 * i], &state[4 * i + 1], &state[4 * i + 2], &state[4 * i + 3], &tau[i]});
  example::PsmcJointController c;
  if (c.on_configure(model, {{"lambda", {0.1, 0.1, 0.1, 0.1}}}, joints) != CallbackReturn::SUCCESS) return 1;
  // a wrong parameter is refused at configure, with the key in the message
  example::PsmcJointController bad;
  if (bad.on_configure(model, {{"K_P", {200, 200, 100}}}, joints) != CallbackReturn::FAILURE) return 1;
  if (c.on_activate() != CallbackReturn::SUCCESS) return 1;
  Eigen::VectorXd q_d = Eigen::VectorXd::Constant(model.k, 0.05);
  c.set_reference(q_d);
  const double T = c.controller().period();
  for (int n = 0; n < 3; ++n) {
    if (c.update(n * T, T) != example::ReturnType::OK) return 1;
  }
  psmc::ControllerGains g = c.controller().gains();
  g.K_P *= 0.5;
  if (!c.on_gains(g)) return 1;
  if (c.update(3 * T, T) != example::ReturnType::OK) return 1;
  std::printf("ros2-style controller: 4 samples, K_P now %.0f, tau_m [N m] =", c.controller().gains().K_P[0]);
  for (const double t : tau) std::printf(" %.3f", t);
  std::printf("\n");
  return 0;
}
