#pragma once
// Where psmc finds its shipped data (models/, scenarios/, tools/), and reading a file whole.
#include <optional>
#include <string>
#include <vector>

namespace psmc::io {

/// The data roots searched, in order (README.md, "Using the library"; docs/layout.md):
/// $PSMC_DATA_DIR alone if set; else, for D the directory of the psmc_io library (or of the
/// executable it is linked into) and then of the running executable: D/../share/psmc
/// (<prefix>/lib, <prefix>/bin), D/share/psmc (the build tree, whose build/share/psmc links to the
/// source tree) and, when D is lib*/<dir>, D/../../share/psmc (<prefix>/lib/<multiarch>).
std::vector<std::string> data_roots();

/// The directory `sub` of the shipped data: the environment variable `env_name` if set, else
/// ROOT/`sub` for the first of data_roots() holding `probe`; none holding it: the first root's.
std::string data_dir(const char* env_name, const char* sub, const char* probe);

/// The whole text of the file at `path`, or nothing if it cannot be opened.
std::optional<std::string> read_text_file(const std::string& path);

}  // namespace psmc::io
