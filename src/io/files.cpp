// Result files that appear only complete (docs/hardening.md, "Safe outputs").
#include "psmc/io/files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "psmc/errors.hpp"

namespace psmc::io {

void ensure_directory(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) throw InputError(dir, "", "cannot create the output directory");
}

std::string temporary_path(const std::string& path) {
  // hidden, same directory (so the rename stays on one file system), unique per process
  const std::filesystem::path p(path);
  std::string name = ".";
  name.append(p.filename().string()).append(".partial-").append(std::to_string(::getpid()));
  return (p.parent_path() / name).string();
}

void commit_file(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    // report the rename's error, not the clean-up's
    const std::string why = ec.message();
    std::error_code ec_rm;
    std::filesystem::remove(tmp, ec_rm);
    throw InputError(path, "", "cannot move the finished file into place: " + why);
  }
}

std::FILE* open_temporary(const std::string& tmp, const std::string& path) {
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw InputError(path, "", std::string("cannot open for writing: ") + std::strerror(errno));
  return f;
}

void finish_file(std::FILE* f, const std::string& tmp, const std::string& path) {
  // every byte must have reached the disk before the file gets its final name
  const bool ok = std::fflush(f) == 0 && !std::ferror(f) && ::fsync(::fileno(f)) == 0;
  const int err = errno;
  if (std::fclose(f) != 0 || !ok) {
    const int e = ok ? errno : err;
    std::remove(tmp.c_str());
    throw InputError(path, "", std::string("write failed: ") + std::strerror(e));
  }
  commit_file(tmp, path);
}

void write_file_atomically(const std::string& path, const std::function<void(std::FILE*)>& write) {
  const std::string tmp = temporary_path(path);
  std::FILE* f = open_temporary(tmp, path);
  try {
    write(f);
  } catch (...) {
    // the writer failed: nothing may remain, neither the temporary nor a final file
    std::fclose(f);
    std::remove(tmp.c_str());
    throw;
  }
  finish_file(f, tmp, path);
}

void write_text_atomically(const std::string& path, const std::string& text) {
  write_file_atomically(path, [&text](std::FILE* f) { std::fwrite(text.data(), 1, text.size(), f); });
}

void prepare_output_directory(const std::string& dir, const std::vector<std::string>& files, bool force) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(dir, "", "--out names an existing file, not a directory; choose a directory");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec))
    throw InputError(dir, "", "cannot create the output directory" + (ec ? ": " + ec.message() : std::string()));
  // writable: a probe file must be creatable (access() would lie for root or read-only mounts)
  const std::string probe = temporary_path((fs::path(dir) / "write-probe").string());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0)
    throw InputError(dir, "", std::string("output directory is not writable: ") + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
  if (force) return;
  // results of another run: any file this command would write, or a metrics.json
  std::vector<std::string> names = files;
  names.emplace_back("metrics.json");
  for (const std::string& n : names)
    if (fs::exists(fs::path(dir) / n, ec)) {
      std::string msg = "already contains results (";
      msg.append(n).append("); pass --force to overwrite them, or choose another --out");
      throw InputError(dir, "", msg);
    }
}

}  // namespace psmc::io
