// The process's malloc: which one runs, and the setting a training run
// wants from it.
//
//   dtcl::retain_freed_memory();   // at the start of a training run
#pragma once

#include <string>

namespace dtcl {

/// Name of the malloc the process runs on (from /proc/self/maps):
/// "tcmalloc_minimal", "jemalloc", ... or "glibc malloc".
std::string loaded_allocator();

/// Asks tcmalloc to keep the memory freed to it instead of returning it to
/// the system bit by bit (its release rate 0, as TCMALLOC_RELEASE_RATE=0).
/// A training step frees and allocates the same large tensors every step;
/// pages handed back are faulted in and zeroed again by the next step: on
/// DTCLMapper-l 0.42 M extra page faults in three steps, ~2 % of the step.
/// The resident memory then stays at the run's peak, which a training run
/// reaches every step anyway. Returns false (and does nothing) when the
/// process does not run on tcmalloc.
bool retain_freed_memory();

}  // namespace dtcl
