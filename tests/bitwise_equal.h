// Bitwise tensor equality for tests that require a kernel to reproduce
// another's rounding exactly: same shape, dtype and bytes (so −0 ≠ +0 and a
// NaN equals the same NaN, unlike at::equal).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstring>

namespace dtcl::test {

inline bool bitwise_equal(const at::Tensor& a, const at::Tensor& b) {
  return a.sizes() == b.sizes() && a.scalar_type() == b.scalar_type() &&
         std::memcmp(a.contiguous().data_ptr(), b.contiguous().data_ptr(), a.nbytes()) == 0;
}

}  // namespace dtcl::test
