// psmc codegen: the compiled kernels of a robot's structure as C++ (docs/dynamics.md, "Compiled kernels").
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "psmc/dynamics/codegen.hpp"
#include "psmc/errors.hpp"
#include "psmc/io/files.hpp"

namespace psmc::cli {

void add_codegen_command(CLI::App& app) {
  struct Opts {
    RobotOptions robot;
    std::string symbol, out;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "codegen", "write the robot's compiled kernels (q'', M, g, dg/dq as straight-line C++) for src/dynamics/compiled/");
  o->robot.add_to(*sub);
  sub->add_option("--symbol", o->symbol, "C++ name of the kernels (psmc::compiled::SYMBOL)")->required();
  sub->add_option("--out", o->out, "file to write (default: standard output)");
  sub->callback([o]() {
    bool identifier = !o->symbol.empty() && !(o->symbol[0] >= '0' && o->symbol[0] <= '9');
    for (const char ch : o->symbol)
      identifier = identifier && ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_');
    if (!identifier) throw InputError("", "--symbol", "expected a C++ identifier (letters, digits, _), got '" + o->symbol + "'");
    const GeneratedKernels gen = generate_kernels(o->robot.load(), o->symbol);
    if (o->out.empty()) std::cout << gen.source;
    else io::write_text_atomically(o->out, gen.source);
    std::cerr << "psmc codegen: " << gen.derived << " derived parameters; operations per call: forward dynamics "
              << gen.ops.forward_dynamics << ", M " << gen.ops.mass << ", g " << gen.ops.gravity << ", dg/dq "
              << gen.ops.gravity_jacobian << "\n";
  });
}

}  // namespace psmc::cli
