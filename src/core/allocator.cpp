#include "core/allocator.h"

#include <dlfcn.h>
#include <gperftools/malloc_extension.h>

#include <fstream>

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
  // gperftools' MallocExtension::instance(), looked up at run time: present
  // when tcmalloc is linked (DTCL_ALLOCATOR tcmalloc), absent in a
  // system-malloc build, which must still link. The setting itself is a
  // virtual call, which needs no symbol.
  using Instance = MallocExtension* (*)();
  void* sym = dlsym(RTLD_DEFAULT, "_ZN15MallocExtension8instanceEv");
  if (sym == nullptr) return false;
  MallocExtension* ext = reinterpret_cast<Instance>(sym)();
  if (ext == nullptr) return false;
  ext->SetMemoryReleaseRate(0.0);
  return ext->GetMemoryReleaseRate() == 0.0;
}

}  // namespace dtcl
