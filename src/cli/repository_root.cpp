#include "cli/repository_root.h"

#include <unistd.h>

#include <filesystem>
#include <system_error>
#include <vector>

namespace dtcl::cli {

namespace fs = std::filesystem;

std::string repository_root() {
  std::vector<fs::path> starts;
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n > 0) starts.push_back(fs::path(std::string(buf, static_cast<size_t>(n))).parent_path());
  starts.push_back(fs::current_path());
  for (fs::path p : starts) {
    for (; !p.empty(); p = p.parent_path()) {
      std::error_code ec;
      if (fs::is_directory(p / "configs" / "_base_", ec)) return p.string();
      if (p == p.root_path()) break;
    }
  }
  return "";
}

}  // namespace dtcl::cli
