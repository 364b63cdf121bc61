#pragma once
// Where psmc finds its shipped data (models/, scenarios/, tools/), and reading a file whole.
#include <optional>
#include <string>

namespace psmc::io {

/// The directory `sub` of the shipped data: the environment variable `env_name` if set,
/// else the source tree when it holds `probe`, else the installed share/psmc/`sub`.
std::string data_dir(const char* env_name, const char* sub, const char* probe);

/// The whole text of the file at `path`, or nothing if it cannot be opened.
std::optional<std::string> read_text_file(const std::string& path);

}  // namespace psmc::io
