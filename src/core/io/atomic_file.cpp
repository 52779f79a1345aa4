#include "core/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace dtcl::io {
namespace fs = std::filesystem;

namespace {
/// fsyncs `path`: 0, or the errno of a failed fsync (a file that cannot be
/// opened is not an error here).
int fsync_path(const std::string& path, bool directory) {
  int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return 0;
  const int err = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  return err;
}
}  // namespace

void make_dirs(const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  fs::create_directories(path, ec);
  DTCL_CHECK(!ec, ErrorKind::kIo, path, "cannot create directory: ", ec.message());
}

void write_atomic(const std::string& path, const std::function<void(const std::string&)>& writer) {
  const fs::path target(path);
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  DTCL_CHECK(fs::is_directory(parent), ErrorKind::kIo, path,
             "directory does not exist: ", parent.string());
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    writer(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  DTCL_CHECK(fs::exists(tmp), ErrorKind::kIo, path, "writer produced no file");
  std::error_code ec;
  // A full disk can surface only here (delayed allocation, NFS).
  if (const int err = fsync_path(tmp, false); err != 0) {
    fs::remove(tmp, ec);
    DTCL_FAIL(ErrorKind::kIo, path, "cannot flush to disk (disk full?): ", std::strerror(err));
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    DTCL_FAIL(ErrorKind::kIo, path, "cannot rename temporary file: ", ec.message());
  }
  fsync_path(parent.string(), true);
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  write_atomic(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    DTCL_CHECK(out.good(), ErrorKind::kIo, path, "cannot open for writing: ", std::strerror(errno));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    DTCL_CHECK(out.good(), ErrorKind::kIo, path,
               "write failed (disk full?): ", std::strerror(errno));
  });
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  DTCL_CHECK(in.good(), ErrorKind::kIo, path, "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace dtcl::io
