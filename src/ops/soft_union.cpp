// Soft union: checks, dispatch and the pure-ATen reference.
#include "ops/soft_union.h"

#include <ATen/ATen.h>

#include "ops/detail/kernels.h"

namespace dtcl::ops {

at::Tensor soft_union(const at::Tensor& occ, KernelImpl impl) {
  TORCH_CHECK(occ.dim() >= 1, "soft_union: expected occupancies [N, ...], got a scalar");
  TORCH_CHECK(at::isFloatingType(occ.scalar_type()),
              "soft_union: expected floating occupancies, got ", occ.scalar_type());
  if (occ.size(0) == 0) return at::zeros(occ.sizes().slice(1), occ.options());
  if (use_fast_kernel(impl, occ, "soft_union")) return detail::soft_union_fast(occ);
  return 1 - (1 - occ).prod(0);
}

}  // namespace dtcl::ops
