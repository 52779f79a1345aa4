// BEV pooling (bev_pool and its depth × context form bev_pool_depth): checks,
// voxel ids, dispatch and the pure-ATen reference (index_add of the kept rows
// into a [B·Z·X·Y, C] grid; bev_pool_depth's reference first forms the lifted
// outer product).
#include "ops/bev_pool.h"

#include "ops/detail/kernels.h"

namespace dtcl::ops {
namespace {

constexpr const char* kOp = "bev_pool";

/// Voxel id of every point in the channel-last grid [B, Z, X, Y], −1 where the
/// point is outside the grid.
at::Tensor voxel_ids(const at::Tensor& coords, const BevPoolGrid& g) {
  const at::Tensor x = coords.select(1, 0), y = coords.select(1, 1);
  const at::Tensor z = coords.select(1, 2), b = coords.select(1, 3);
  const at::Tensor inside = (x >= 0) & (x < g.nx) & (y >= 0) & (y < g.ny) & (z >= 0) & (z < g.nz) &
                            (b >= 0) & (b < g.batch);
  const at::Tensor id = ((b * g.nz + z) * g.nx + x) * g.ny + y;
  return at::where(inside, id, at::full_like(id, -1));
}

at::Tensor reference(const at::Tensor& features, const at::Tensor& ids, const BevPoolGrid& g) {
  const int64_t C = features.size(1);
  const at::Tensor kept = at::nonzero(ids >= 0).view({-1});
  const at::Tensor grid =
      at::zeros({g.batch * g.nz * g.nx * g.ny, C}, features.options())
          .index_add(0, ids.index_select(0, kept), features.index_select(0, kept));
  return grid.view({g.batch, g.nz, g.nx, g.ny, C}).permute({0, 4, 1, 2, 3}).contiguous();
}

/// Checks coords [n, 4] int64 on `features`' device and a positive grid.
void check_coords(const char* op, const at::Tensor& coords, int64_t n, const at::Tensor& features,
                  const BevPoolGrid& grid) {
  TORCH_CHECK(coords.dim() == 2 && coords.size(0) == n && coords.size(1) == 4, op,
              ": expected coords [", n, ", 4] (x, y, z, b), got ", coords.sizes());
  TORCH_CHECK(coords.scalar_type() == at::kLong, op, ": expected int64 coords, got ",
              coords.scalar_type());
  TORCH_CHECK(coords.device() == features.device(), op,
              ": expected features and coords on one device");
  TORCH_CHECK(grid.batch > 0 && grid.nz > 0 && grid.nx > 0 && grid.ny > 0, op,
              ": expected a positive grid, got B=", grid.batch, " Z=", grid.nz, " X=", grid.nx,
              " Y=", grid.ny);
}

at::Tensor grid_view(const at::Tensor& flat, const BevPoolGrid& g) {
  return flat.view({g.batch, flat.size(1), g.nz, g.nx, g.ny});
}

}  // namespace

at::Tensor bev_pool(const at::Tensor& features, const at::Tensor& coords, const BevPoolGrid& grid,
                    KernelImpl impl) {
  TORCH_CHECK(features.dim() == 2, kOp, ": expected features [N, C], got ", features.sizes());
  TORCH_CHECK(at::isFloatingType(features.scalar_type()), kOp, ": expected floating features, got ",
              features.scalar_type());
  check_coords(kOp, coords, features.size(0), features, grid);
  const at::Tensor ids = voxel_ids(coords, grid);
  if (use_fast_kernel(impl, features, kOp)) {
    return grid_view(detail::bev_pool_fast(features, ids, grid.batch, grid.nz * grid.nx * grid.ny),
                     grid);
  }
  return reference(features, ids, grid);
}

at::Tensor bev_pool_depth(const at::Tensor& depth, const at::Tensor& context,
                          const at::Tensor& coords, const BevPoolGrid& grid, KernelImpl impl) {
  constexpr const char* op = "bev_pool_depth";
  TORCH_CHECK(depth.dim() == 4, op, ": expected depth [M, D, h, w], got ", depth.sizes());
  TORCH_CHECK(at::isFloatingType(depth.scalar_type()), op, ": expected floating depth, got ",
              depth.scalar_type());
  const int64_t M = depth.size(0), h = depth.size(2), w = depth.size(3);
  TORCH_CHECK(
      context.dim() == 4 && context.size(0) == M && context.size(2) == h && context.size(3) == w,
      op, ": expected context [", M, ", C, ", h, ", ", w, "], got ", context.sizes());
  TORCH_CHECK(context.scalar_type() == depth.scalar_type() && context.device() == depth.device(),
              op, ": expected depth and context of one dtype on one device, got ",
              depth.scalar_type(), " and ", context.scalar_type());
  check_coords(op, coords, depth.numel(), depth, grid);
  const at::Tensor ids = voxel_ids(coords, grid);
  if (use_fast_kernel(impl, depth, op)) {
    return grid_view(
        detail::bev_pool_depth_fast(depth, context, ids, grid.batch, grid.nz * grid.nx * grid.ny),
        grid);
  }
  const at::Tensor lifted = depth.unsqueeze(-1) * context.permute({0, 2, 3, 1}).unsqueeze(1);
  return reference(lifted.reshape({-1, context.size(1)}), ids, grid);
}

}  // namespace dtcl::ops
