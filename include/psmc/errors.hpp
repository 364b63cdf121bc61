#pragma once
// Error types shared by every area. A message always says where (file, element
// or key) and what was expected, so a user can fix the input without reading code.
#include <stdexcept>
#include <string>

namespace psmc {

/// Base of every error psmc throws on purpose.
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Malformed user input: a model, actuator, parameter or scenario file, or a CLI value.
/// what() reads "FILE: KEY: MESSAGE" (parts that are empty are left out).
struct InputError : Error {
  InputError(const std::string& file_, const std::string& key_, const std::string& message_)
      : Error(compose(file_, key_, message_)), file(file_), key(key_), message(message_) {}
  std::string file;     ///< path of the offending file ("" for a CLI value)
  std::string key;      ///< element, key or field inside it
  std::string message;  ///< what is wrong, without the file and the key
 private:
  static std::string compose(const std::string& f, const std::string& k, const std::string& m) {
    std::string s;
    if (!f.empty()) s += f + ": ";
    if (!k.empty()) s += k + ": ";
    return s + m;
  }
};

/// A model that parses but is physically invalid or violates an assumption of the method
/// (e.g. the uniqueness condition of docs/method.md §2).
struct ModelError : Error {
  using Error::Error;
};

/// An offline design that cannot be carried out (e.g. LQ on a non-stabilisable pair).
struct DesignError : Error {
  using Error::Error;
};

/// A closed loop that the guard before a run found unstable (check_loop_guard, docs/stability.md);
/// what() names the joint, the mode, the operating point and the fixes. The CLI exits 3.
struct UnstableLoopError : Error {
  using Error::Error;
};

/// A run or a batch stopped early through SimOptions::stop (SIGINT, SIGTERM): nothing of it was
/// written. The CLI exits 128 + the signal number.
struct InterruptedError : Error {
  using Error::Error;
};

}  // namespace psmc
