#pragma once
// Files in tests: the whole text of a file the code under test wrote or the repository holds.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace psmc::test {

/// The whole content of the file at p ("" if it cannot be opened).
inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace psmc::test
