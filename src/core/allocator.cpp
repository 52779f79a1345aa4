#include "core/allocator.h"

#include <fstream>

// gperftools' C entry point, resolved at run time: present when tcmalloc is
// linked (DTCL_ALLOCATOR tcmalloc), null in a system-malloc build.
extern "C" void MallocExtension_SetMemoryReleaseRate(double rate) __attribute__((weak));

namespace dtcl {

std::string loaded_allocator() {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find("libtcmalloc_minimal") != std::string::npos) return "tcmalloc_minimal";
    if (line.find("libtcmalloc") != std::string::npos) return "tcmalloc";
    if (line.find("libjemalloc") != std::string::npos) return "jemalloc";
    if (line.find("libmimalloc") != std::string::npos) return "mimalloc";
  }
  return "glibc malloc";
}

bool retain_freed_memory() {
  if (MallocExtension_SetMemoryReleaseRate == nullptr) return false;
  MallocExtension_SetMemoryReleaseRate(0.0);
  return true;
}

}  // namespace dtcl
