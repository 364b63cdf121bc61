#include <sstream>

#include "commands.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/robot_files.hpp"

namespace psmc::cli {

void RobotOptions::add_to(CLI::App& app, const std::string& role) {
  app.add_option("--urdf", urdf, "robot chain (URDF), with --actuators; " + role);
  app.add_option("--actuators", actuators, "actuator file (YAML), with --urdf; " + role);
}

Model RobotOptions::load() const {
  if (urdf.empty() != actuators.empty())
    throw InputError("", "--urdf/--actuators", "give both or neither (default: the built-in compact4)");
  return urdf.empty() ? io::load_default_robot() : io::load_robot(urdf, actuators);
}

Eigen::VectorXd parse_vector(const std::string& text, int n, const std::string& option, bool per_joint) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double x = std::stod(item, &used);
      while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
      if (used != item.size() || !std::isfinite(x)) throw std::invalid_argument(item);
      v.push_back(x);
    } catch (const std::exception&) {
      throw InputError("", option, "expected comma-separated numbers, got '" + item + "'");
    }
  }
  if (static_cast<int>(v.size()) != n)
    throw InputError("", option, "expected " + std::to_string(n) + " values" + (per_joint ? " (one per joint)" : "") +
                                     ", got " + std::to_string(v.size()));
  return Eigen::Map<Eigen::VectorXd>(v.data(), n);
}

}  // namespace psmc::cli
