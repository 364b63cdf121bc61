#include "psmc/io/paths.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace psmc::io {

namespace fs = std::filesystem;

namespace {

// An object of this library: its address tells dladdr which file the library was loaded from.
const char kAnchor = 0;

// The directory of the file this library was loaded from: the psmc_io shared library, or the
// executable it is linked into (static build); empty when unknown.
fs::path own_object_dir() {
  Dl_info info{};
  if (dladdr(&kAnchor, &info) != 0 && info.dli_fname != nullptr &&
      info.dli_fname[0] != '\0') {
    std::error_code ec;
    const fs::path p = fs::canonical(info.dli_fname, ec);
    if (!ec) return p.parent_path();
  }
  return {};
}

// The directory of the running executable (/proc/self/exe); empty when unknown.
fs::path exe_dir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p.parent_path();
}

}  // namespace

std::vector<std::string> data_roots() {
  // $PSMC_DATA_DIR overrides: the only root when set
  if (const char* env = std::getenv("PSMC_DATA_DIR"); env != nullptr && env[0] != '\0') return {env};
  std::vector<std::string> roots;
  // D/../share/psmc: <prefix>/lib or <prefix>/bin; D/share/psmc: the build tree (the libraries
  // and the CLI sit in build/, next to build/share/psmc); D/../../share/psmc: <prefix>/lib/<multiarch>
  auto add = [&roots](const fs::path& prefix) {
    const std::string root = (prefix / "share" / "psmc").string();
    if (std::find(roots.begin(), roots.end(), root) == roots.end()) roots.push_back(root);
  };
  for (const fs::path& d : std::array{own_object_dir(), exe_dir()}) {
    if (d.empty()) continue;
    add(d.parent_path());
    add(d);
    if (d.parent_path().filename().string().starts_with("lib")) add(d.parent_path().parent_path());
  }
  return roots;
}

std::string data_dir(const char* env_name, const char* sub, const char* probe) {
  if (const char* env = std::getenv(env_name)) return env;
  const std::vector<std::string> roots = data_roots();
  for (const std::string& root : roots) {
    const fs::path dir = fs::path(root) / sub;
    std::error_code ec;
    if (fs::exists(dir / probe, ec)) return dir.string();
  }
  // nothing found: the first candidate, so that a missing file's message names a real place
  return roots.empty() ? std::string(sub) : (fs::path(roots.front()) / sub).string();
}

std::optional<std::string> read_text_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace psmc::io
