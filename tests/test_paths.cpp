#include "test_paths.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>

namespace dtcl::test {
namespace fs = std::filesystem;

std::string source_dir() {
  if (const char* e = std::getenv("DTCL_SOURCE_DIR")) return e;
  return DTCL_SOURCE_DIR;
}

std::string shared_dir() {
  if (const char* e = std::getenv("DTCL_SHARED_DIR")) return e;
  return (fs::path(source_dir()).parent_path() / "shared").string();
}

std::string fixtures_dir() { return shared_dir() + "/fixtures"; }

std::string missing_fixture(const std::string& path) {
  std::error_code ec;
  if (fs::exists(path, ec)) return "";
  // The shallowest missing directory says what to fix (no ../shared at
  // all, or one data set of it).
  fs::path first = path;
  for (fs::path p = fs::path(path).parent_path(); !p.empty() && !fs::exists(p, ec);
       p = p.parent_path()) {
    first = p;
    if (p == p.root_path()) break;
  }
  std::string msg = "test fixture not found: " + path;
  if (first != fs::path(path)) msg += " (" + first.string() + " does not exist)";
  return msg + "; the fixtures are read from " + fixtures_dir() +
         " (../shared/fixtures beside the repository; DTCL_SHARED_DIR replaces ../shared)";
}

std::string make_temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  const fs::path p =
      fs::temp_directory_path() /
      ("dtcl_test_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

}  // namespace dtcl::test
