// KernelImpl: which implementation of an op in this layer runs.
//
// Every op in src/ops has a fast CPU kernel (at::parallel_for, hand-written
// forward and backward wrapped in a torch::autograd::Function) and a pure-ATen
// reference composed from grid_sample / index_add / gather that autograd
// differentiates. kAuto picks the fast kernel for CPU tensors and the
// reference on every other device (the reference is device-generic).
//
//   auto out = dtcl::ops::ms_deform_attn(v, shapes, starts, loc, w,
//                                        dtcl::ops::KernelImpl::kReference);
#pragma once

#include <ATen/core/Tensor.h>

#include <ostream>

namespace dtcl::ops {

enum class KernelImpl {
  kAuto,       ///< fast kernel on CPU tensors, reference elsewhere
  kFast,       ///< fast CPU kernel (CPU tensors only)
  kReference,  ///< pure-ATen composition, any device
};

/// "auto", "fast" or "reference".
const char* to_string(KernelImpl impl);
std::ostream& operator<<(std::ostream& os, KernelImpl impl);

/// Resolves `impl` for an op whose inputs live where `t` lives: true when the
/// fast kernel runs. Throws (TORCH_CHECK) for kFast on a non-CPU tensor.
/// `op` names the op in the error message.
bool use_fast_kernel(KernelImpl impl, const at::Tensor& t, const char* op);

/// The threads the fast kernels' at::parallel_for spreads a large range over:
/// at::get_num_threads() when this layer was compiled with OpenMP, 1 when it
/// was not (the kernels would then run on the calling thread only). Printed
/// in the start-up lines of `dtcl train` and `dtcl bench`.
int kernel_threads();

}  // namespace dtcl::ops
