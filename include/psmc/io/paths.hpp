#pragma once
// Where psmc finds its shipped data (models/, scenarios/, tools/).
#include <string>

namespace psmc::io {

/// The directory `sub` of the shipped data: the environment variable `env_name` if set,
/// else the source tree when it holds `probe`, else the installed share/psmc/`sub`.
std::string data_dir(const char* env_name, const char* sub, const char* probe);

}  // namespace psmc::io
