#include "core/threads.h"

#include <ATen/Parallel.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "core/allocator.h"
#include "core/parallel_for.h"

namespace dtcl {

int core_count() { return worker_threads(0); }

bool has_spare_core() { return core_count() > at::get_num_threads(); }

int configure_threads(int n) {
  n = worker_threads(n);
  at::set_num_threads(n);
  return at::get_num_threads();
}

std::string loaded_blas() {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  std::string found = "unknown";
  while (std::getline(maps, line)) {
    if (line.find("openblas-openmp") != std::string::npos ||
        line.find("openblas0-openmp") != std::string::npos)
      return "openblas-openmp";
    if (line.find("libopenblas") != std::string::npos)
      found = "openblas";
    else if (line.find("libmkl") != std::string::npos)
      found = "mkl";
    else if (found == "unknown" && line.find("/blas/libblas") != std::string::npos)
      found = "reference-blas";
  }
  return found;
}

std::string runtime_summary() {
  std::ostringstream os;
  os << "threads: intra-op " << at::get_num_threads() << ", inter-op "
     << at::get_num_interop_threads() << ", cores " << core_count() << "; BLAS: " << loaded_blas()
     << "; allocator: " << loaded_allocator();
  return os.str();
}

}  // namespace dtcl
