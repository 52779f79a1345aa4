// BEV pooling: checks, voxel ids, dispatch and the pure-ATen reference
// (index_add of the kept rows into a [B·Z·X·Y, C] grid).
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
  const at::Tensor inside = (x >= 0) & (x < g.nx) & (y >= 0) & (y < g.ny) & (z >= 0) &
                            (z < g.nz) & (b >= 0) & (b < g.batch);
  const at::Tensor id = ((b * g.nz + z) * g.nx + x) * g.ny + y;
  return at::where(inside, id, at::full_like(id, -1));
}

at::Tensor reference(const at::Tensor& features, const at::Tensor& ids, const BevPoolGrid& g) {
  const int64_t C = features.size(1);
  const at::Tensor kept = at::nonzero(ids >= 0).view({-1});
  const at::Tensor grid = at::zeros({g.batch * g.nz * g.nx * g.ny, C}, features.options())
                              .index_add(0, ids.index_select(0, kept),
                                         features.index_select(0, kept));
  return grid.view({g.batch, g.nz, g.nx, g.ny, C}).permute({0, 4, 1, 2, 3}).contiguous();
}

}  // namespace

at::Tensor bev_pool(const at::Tensor& features, const at::Tensor& coords, const BevPoolGrid& grid,
                    KernelImpl impl) {
  TORCH_CHECK(features.dim() == 2, kOp, ": expected features [N, C], got ", features.sizes());
  TORCH_CHECK(at::isFloatingType(features.scalar_type()), kOp,
              ": expected floating features, got ", features.scalar_type());
  TORCH_CHECK(coords.dim() == 2 && coords.size(0) == features.size(0) && coords.size(1) == 4, kOp,
              ": expected coords [", features.size(0), ", 4] (x, y, z, b), got ", coords.sizes());
  TORCH_CHECK(coords.scalar_type() == at::kLong, kOp, ": expected int64 coords, got ",
              coords.scalar_type());
  TORCH_CHECK(coords.device() == features.device(), kOp,
              ": expected features and coords on one device");
  TORCH_CHECK(grid.batch > 0 && grid.nz > 0 && grid.nx > 0 && grid.ny > 0, kOp,
              ": expected a positive grid, got B=", grid.batch, " Z=", grid.nz, " X=", grid.nx,
              " Y=", grid.ny);
  const at::Tensor ids = voxel_ids(coords, grid);
  if (use_fast_kernel(impl, features, kOp)) {
    const at::Tensor flat =
        detail::bev_pool_fast(features, ids, grid.batch, grid.nz * grid.nx * grid.ny);
    return flat.view({grid.batch, features.size(1), grid.nz, grid.nx, grid.ny});
  }
  return reference(features, ids, grid);
}

}  // namespace dtcl::ops
