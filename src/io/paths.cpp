#include "psmc/io/paths.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace psmc::io {

std::string data_dir(const char* env_name, const char* sub, const char* probe) {
  // environment first, then the source tree, then the install prefix
  if (const char* env = std::getenv(env_name)) return env;
  const std::filesystem::path src = std::filesystem::path(PSMC_SOURCE_DIR) / sub;
  if (std::filesystem::exists(src / probe)) return src.string();
  return std::string(PSMC_INSTALL_DATADIR) + "/" + sub;
}

std::optional<std::string> read_text_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace psmc::io
