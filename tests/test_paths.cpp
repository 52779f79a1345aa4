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

std::string make_temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  const fs::path p = fs::temp_directory_path() /
                     ("dtcl_test_" + tag + "_" + std::to_string(::getpid()) + "_" +
                      std::to_string(counter++));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

}  // namespace dtcl::test
