#pragma once
// The names every layer shares: the vector views of the library's function signatures and
// forward declarations of its main types, so that a header needs only what it uses.
#include <Eigen/Core>

namespace psmc {

/// Read-only view of a vector argument: any Eigen vector expression of doubles, no copy.
using VecRef = Eigen::Ref<const Eigen::VectorXd>;
/// Writable view of a vector argument (an output of a fixed size, e.g. a segment of a state).
using VecMut = Eigen::Ref<Eigen::VectorXd>;

struct Link;
struct Model;
struct Data;
struct Sensors;
struct Reference;
struct Command;
struct ControllerParams;
class Controller;
class Plant;
struct SimOptions;
struct SimResult;
class Simulator;
class Recorder;
struct Scenario;
struct ScenarioResult;

}  // namespace psmc
