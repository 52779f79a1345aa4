// Soft union of occupancy maps: u = 1 − Π_n (1 − occ[n]) over the first
// dimension (the probability that at least one of N independent soft
// occupancies covers a cell; MCL's per-class map of rasterised instances).
//
//   at::Tensor occ = dtcl::ops::polyline_raster(pts, w, opt);  // [N, 400, 200]
//   at::Tensor map = dtcl::ops::soft_union(occ);               // [400, 200]
//
// The reference is the ATen formula `1 - (1 - occ).prod(0)`. Autograd's
// prod backward takes a several-pass path as soon as one factor is exactly
// zero — which every cell on a rasterised line's centre (occ = 1) is — so the
// fast kernel computes ∂u/∂occ[n] = Π_{m≠n} (1 − occ[m]) directly with prefix
// and suffix products: one pass forward, two backward, exact for zeros.
#pragma once

#include <ATen/core/Tensor.h>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// occ [N, ...] floating, N >= 0. Returns occ's trailing shape; N = 0 gives zeros.
at::Tensor soft_union(const at::Tensor& occ, KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
