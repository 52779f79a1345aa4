// NumPy .npy files (format 1.0) from tensors, for tensor-by-tensor comparison
// with a Python implementation (`np.load`).
//
//   write_npy("raw/bev.npy", bev);   // float32 [C, H, W] → '<f4', C order
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace dtcl::writers {

/// The .npy bytes of `t` (moved to CPU, made contiguous): float32, float64,
/// int64, int32, uint8 and bool; little-endian, C order. Throws
/// dtcl::Error(kData, "npy") for another dtype.
std::string npy_bytes(const at::Tensor& t);

/// Writes npy_bytes(t) to `path` atomically (dtcl::Error(kIo) on failure).
void write_npy(const std::string& path, const at::Tensor& t);

}  // namespace dtcl::writers
