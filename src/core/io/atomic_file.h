// Atomic file writes: write to "<path>.tmp.<pid>", fsync, rename over <path>.
// A crash mid-write never damages the previous file. Errors (unwritable
// directory, full disk) are thrown as dtcl::Error(kIo, path, ...).
//
//   dtcl::io::write_file_atomic("out/results.json", text);
//   dtcl::io::write_atomic("ckpt.pt", [&](const std::string& tmp) { torch::save(m, tmp); });
#pragma once

#include <functional>
#include <string>

namespace dtcl::io {

/// Writes `contents` to `path` atomically.
void write_file_atomic(const std::string& path, const std::string& contents);

/// Calls `writer(tmp_path)` to produce the file, then fsyncs and renames it
/// over `path`. If the writer throws, the temporary file is removed and the
/// previous `path` is left untouched.
void write_atomic(const std::string& path,
                  const std::function<void(const std::string& tmp_path)>& writer);

/// Reads a whole file; throws dtcl::Error(kIo) naming the path if missing.
std::string read_file(const std::string& path);

/// Creates a directory and its parents; throws kIo if impossible.
void make_dirs(const std::string& path);

}  // namespace dtcl::io
