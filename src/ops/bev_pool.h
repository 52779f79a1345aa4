// BEV pooling for LSS (model.md §3.3): sums lifted frustum features into
// their voxels.
//
// Every lifted point n carries a feature row features[n, :] and an integer
// voxel coordinate coords[n] = (x, y, z, b) (BEVFusion's geom_feats order:
// x along the grid's first axis, y the second, z height, b the batch index).
// The output is the per-voxel sum in the layout [B, C, Z, X, Y]; LSS then
// concatenates Z into channels (Z = 1 for DTCLMapper-l) and transposes (X, Y)
// to the (rows = y, cols = x) BEV layout. Points whose coordinate lies
// outside [0, X) × [0, Y) × [0, Z) × [0, B) are dropped (both
// implementations), so the caller need not filter them.
//
//   // 6 cameras x 68 depths x 15 x 25 pixels of 256 ch into a 200 x 400 grid
//   dtcl::ops::BevPoolGrid grid{/*batch=*/1, /*nz=*/1, /*nx=*/200, /*ny=*/400};
//   at::Tensor bev = dtcl::ops::bev_pool(feats,   // [153000, 256]
//                                        coords,  // int64 [153000, 4]
//                                        grid);   // -> [1, 256, 1, 200, 400]
//
// The fast kernels bucket the points by voxel id (a stable counting sort) and
// sum each voxel's points in parallel over tiles of voxels, writing the
// channel-first output once; their backward reads the output gradient per
// tile. bev_pool is differentiable w.r.t. features.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// Size of the voxel grid.
struct BevPoolGrid {
  int64_t batch = 1;  ///< B
  int64_t nz = 1;     ///< Z, height cells
  int64_t nx = 200;   ///< X, cells along the first horizontal axis
  int64_t ny = 400;   ///< Y, cells along the second horizontal axis
};

/// features [N, C] floating; coords int64 [N, 4] (x, y, z, b) on the same
/// device. Returns [B, C, Z, X, Y] (features' dtype), zero where no point falls.
at::Tensor bev_pool(const at::Tensor& features, const at::Tensor& coords, const BevPoolGrid& grid,
                    KernelImpl impl = KernelImpl::kAuto);

/// The BEVPoolv2 form used by LSS: the lifted feature of point (m, d, i, j)
/// is depth[m, d, i, j] · context[m, :, i, j], and the op sums these into the
/// voxels without materialising the [M·D·h·w, C] lifted tensor.
/// depth [M, D, h, w] and context [M, C, h, w] floating (one dtype);
/// coords int64 [M·D·h·w, 4] (x, y, z, b) of the points in (m, d, i, j)
/// order. Returns [B, C, Z, X, Y]; equals
///   bev_pool((depth.unsqueeze(-1) * context.permute({0, 2, 3, 1}).unsqueeze(1))
///                .reshape({-1, C}), coords, grid)
/// which is the reference. Differentiable w.r.t. depth and context.
at::Tensor bev_pool_depth(const at::Tensor& depth, const at::Tensor& context,
                          const at::Tensor& coords, const BevPoolGrid& grid,
                          KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
