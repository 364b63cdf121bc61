#pragma once
// Result files that appear only complete (docs/hardening.md, "Safe outputs"): written under a
// temporary name in their own directory and renamed when complete; output directories checked
// before a command spends time computing.
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace psmc::io {

/// Creates the directory (and parents); throws InputError naming it on failure.
void ensure_directory(const std::string& dir);

/// Safe outputs (docs/hardening.md): a result file is written under a temporary name in its own
/// directory (".NAME.partial-PID") and renamed to its final name only when complete, so a
/// failed or interrupted run never leaves a truncated file under a result's name.
/// `write` fills the open file; it is then flushed, fsync'ed and renamed. If `write` throws,
/// or writing, syncing or renaming fails, the temporary is removed, PATH is left as it was
/// and the error propagates (InputError naming PATH for I/O failures).
void write_file_atomically(const std::string& path, const std::function<void(std::FILE*)>& write);
/// write_file_atomically with TEXT as the whole content (metrics.json, report.md).
void write_text_atomically(const std::string& path, const std::string& text);
/// The temporary name used for PATH (same directory, hidden, unique per process).
std::string temporary_path(const std::string& path);
/// Renames a finished temporary to PATH (atomic on one file system); on failure removes the
/// temporary and throws InputError naming PATH.
void commit_file(const std::string& tmp, const std::string& path);

/// Checks an output directory before a command spends time computing (`--out` of run and
/// paper) and creates it if missing. Throws InputError, naming the directory and what to do,
/// when it is an existing non-directory, cannot be created, has no room for a new file (not
/// writable), or — unless `force` — already holds results: metrics.json or any of `files`
/// (names relative to dir) that the command would write.
void prepare_output_directory(const std::string& dir, const std::vector<std::string>& files, bool force);

/// Opens TMP (the temporary of PATH) for writing; throws InputError naming PATH on failure.
std::FILE* open_temporary(const std::string& tmp, const std::string& path);
/// Flushes, fsyncs and closes f, then renames TMP to PATH (commit_file); on any failure removes
/// TMP and throws InputError naming PATH.
void finish_file(std::FILE* f, const std::string& tmp, const std::string& path);

}  // namespace psmc::io
