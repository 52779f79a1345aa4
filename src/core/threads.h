// Thread and BLAS settings. Call configure_threads() once at start-up.
#pragma once

#include <string>

namespace dtcl {

/// Sets libtorch's intra-op threads to `n` (0 = number of cores) and returns
/// the value in effect.
int configure_threads(int n);

/// One line describing the thread and BLAS setup, e.g.
/// "threads: intra-op 2, inter-op 2, cores 2; BLAS: libopenblas (openmp)".
std::string runtime_summary();

/// Name of the BLAS library the process loaded (from /proc/self/maps), e.g.
/// "openblas-openmp", "reference-blas" or "unknown".
std::string loaded_blas();

/// Whether a core is left over beside libtorch's intra-op threads for
/// background work (cores > at::get_num_threads()). Where none is, a
/// background thread takes a core from one of the model's OpenMP threads
/// and every parallel region then waits at its barrier: on the 2-core
/// machine the tiny model's step went from 0.177 s (batch built in line)
/// to 0.196–0.218 s (built beside it at normal priority) and 0.230 s
/// (SCHED_IDLE, which also stalls the model when it is preempted holding a
/// lock).
bool has_spare_core();

/// Number of logical cores available to the process.
int core_count();

}  // namespace dtcl
