// Bernoulli draws and dropout with libtorch's default CPU generator, the same
// draws in the same order as t.bernoulli_(p) and at::dropout, several times
// faster.
//
// libtorch's CPU bernoulli_ (this build has no MKL) draws element by element
// through a generic serial loop: per element two 32-bit outputs of the
// generator's mt19937 form a 53-bit uniform u, and the element is u < p. That
// loop costs ~5 ns per element; the decoder's attention dropout over
// [160, 350, 350] weights took 100 ms per layer, a tenth of DTCLMapper-b's
// forward. The fast path copies the generator's mt19937 state out (under the
// generator's mutex), extends the engine's output sequence by its linear
// recurrence on one thread, tempers and compares the words on all threads,
// and writes the advanced state back, so a seeded run draws bit for bit what
// libtorch would and every later draw is unchanged too (bernoulli.cpp).
//
//   at::Tensor keep = at::empty({160, 350, 350}, at::kBool);
//   dtcl::ops::bernoulli_fill(keep, 0.9);            // == keep.bernoulli_(0.9)
//   at::Tensor y = dtcl::ops::apply_dropout(x, 0.1, true);  // == at::dropout(x, 0.1, true)
#pragma once

#include <ATen/core/Tensor.h>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// t.bernoulli_(p) with the default CPU generator: each element 1 with
/// probability p. The fast path takes contiguous float or bool CPU tensors;
/// every other tensor (and KernelImpl::kReference) calls bernoulli_ itself.
void bernoulli_fill(at::Tensor& t, double p, KernelImpl impl = KernelImpl::kAuto);

/// at::dropout(x, p, training): x · keep / (1 − p) with keep ~ Bernoulli(1 − p)
/// drawn by bernoulli_fill, differentiable w.r.t. x (the gradient is
/// grad · keep / (1 − p), as at::dropout's). Identity when !training or
/// p == 0. The fast path takes contiguous float CPU tensors (it keeps a
/// 1-byte mask for backward where libtorch keeps a float noise tensor).
at::Tensor apply_dropout(const at::Tensor& x, double p, bool training,
                         KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
