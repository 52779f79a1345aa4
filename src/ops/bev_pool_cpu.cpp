// Fast CPU kernels of BEV pooling.
//
// Both ops first bucket the points by voxel with a stable counting sort (a
// CSR table: offsets per voxel, the kept points of each voxel in input
// order). The forward then runs in parallel over tiles of kTile consecutive
// voxels of one sample: it sums the points of each voxel into a small
// channel-last tile buffer and writes the tile transposed into the
// channel-first output, so every output element is written exactly once (no
// zero-fill of the grid, no separate transpose). Each voxel sums its points in
// input order, as index_add does, and the product depth·context is rounded
// before it is added, as in the reference's lifted tensor: fast and reference
// agree bit for bit in the forward.
//
// Backward, per tile: the output-gradient tile is read transposed into a
// channel-last buffer, and every kept point of the tile reads its voxel's row
// (a copy for bev_pool; a dot product with its context row for the depth
// gradient of bev_pool_depth). The context gradient of bev_pool_depth is
// parallel over channels: channel c of grad_context is owned by one task,
// which walks the points in CSR order (grad row read sequentially, writes
// into a small per-channel image). Deterministic, no atomics.
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "ops/detail/kernels.h"
#include "ops/detail/vec.h"

namespace dtcl::ops::detail {
namespace {

constexpr int64_t kTile = 64;  ///< voxels per task tile (4 cache lines of floats per channel)
constexpr int64_t kAhead = 8;  ///< channels prefetched ahead in the transposed tile copies

/// Row stride of a channel-last tile buffer: C padded so that the kTile rows
/// of one channel do not all map to the same few L1 sets (a stride of C = 256
/// floats is 1 KiB, which would leave 4 sets for the 64 rows).
inline int64_t tile_stride(int64_t C) { return C + 16; }

/// Points bucketed by voxel: the kept points of voxel v (over all samples,
/// v in [0, B·cells)) are point[offset[v] .. offset[v + 1]), in input order.
struct VoxelCsr {
  at::Tensor offset;  ///< int64 [B·cells + 1]
  at::Tensor point;   ///< int64 [kept]
};

VoxelCsr build_voxel_csr(const at::Tensor& voxel_ids, int64_t total_cells) {
  const int64_t N = voxel_ids.size(0);
  const int64_t* id = voxel_ids.data_ptr<int64_t>();
  VoxelCsr csr;
  csr.offset = at::zeros({total_cells + 1}, voxel_ids.options());
  int64_t* off = csr.offset.data_ptr<int64_t>();
  for (int64_t n = 0; n < N; ++n) {
    if (id[n] >= 0) ++off[id[n] + 1];
  }
  for (int64_t v = 0; v < total_cells; ++v) off[v + 1] += off[v];
  csr.point = at::empty({off[total_cells]}, voxel_ids.options());
  int64_t* pt = csr.point.data_ptr<int64_t>();
  std::vector<int64_t> next(off, off + total_cells);
  for (int64_t n = 0; n < N; ++n) {
    if (id[n] >= 0) pt[next[id[n]]++] = n;
  }
  return csr;
}

/// Runs body(b, v0, nv) for every tile of nv ≤ kTile consecutive voxels
/// [v0, v0 + nv) of sample b (v0 counted within the sample), in parallel.
template <typename Body>
void for_each_tile(int64_t batch, int64_t cells, const Body& body) {
  const int64_t tiles = (cells + kTile - 1) / kTile;
  at::parallel_for(0, batch * tiles, 4, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      const int64_t b = t / tiles, v0 = (t % tiles) * kTile;
      body(b, v0, std::min(kTile, cells - v0));
    }
  });
}

/// Forward: out [B, C, cells] (channel-first) = per voxel Σ_points scale(n)·row(n),
/// where source(n) returns {row pointer (C values), scale}.
template <typename scalar_t, typename Source>
void pool_forward(const VoxelCsr& csr, int64_t batch, int64_t cells, int64_t C,
                  const Source& source, scalar_t* out) {
  const int64_t* off = csr.offset.data_ptr<int64_t>();
  const int64_t* pt = csr.point.data_ptr<int64_t>();
  for_each_tile(batch, cells, [&](int64_t b, int64_t v0, int64_t nv) {
    const int64_t ld = tile_stride(C);
    std::vector<scalar_t> acc(static_cast<size_t>(kTile * ld), scalar_t(0));
    for (int64_t j = 0; j < nv; ++j) {
      const int64_t v = b * cells + v0 + j;
      scalar_t* a = acc.data() + j * ld;
      for (int64_t k = off[v]; k < off[v + 1]; ++k) {
        const auto [row, scale] = source(pt[k]);
        axpy<scalar_t>(scale, row, a, C);
      }
    }
    const int64_t bytes = nv * static_cast<int64_t>(sizeof(scalar_t));
    for (int64_t c = 0; c < C; ++c) {
      scalar_t* dst = out + (b * C + c) * cells + v0;
      if (c + kAhead < C) prefetch_bytes(dst + kAhead * cells, bytes, true);
      for (int64_t j = 0; j < nv; ++j) dst[j] = acc[j * ld + c];
    }
  });
}

/// Backward tile pass: for every kept point n, visit(n, g) with g the C
/// gradient values of its voxel (channel-last copy of grad [B, C, cells]).
template <typename scalar_t, typename Visit>
void for_each_point_grad(const VoxelCsr& csr, int64_t batch, int64_t cells, int64_t C,
                         const scalar_t* grad, const Visit& visit) {
  const int64_t* off = csr.offset.data_ptr<int64_t>();
  const int64_t* pt = csr.point.data_ptr<int64_t>();
  for_each_tile(batch, cells, [&](int64_t b, int64_t v0, int64_t nv) {
    const int64_t first = off[b * cells + v0], last = off[b * cells + v0 + nv];
    if (first == last) return;
    const int64_t ld = tile_stride(C);
    std::vector<scalar_t> g(static_cast<size_t>(kTile * ld));
    const int64_t bytes = nv * static_cast<int64_t>(sizeof(scalar_t));
    for (int64_t c = 0; c < C; ++c) {
      const scalar_t* src = grad + (b * C + c) * cells + v0;
      // The tile reads C short runs far apart: ask for the runs kAhead
      // channels ahead so that several are in flight.
      if (c + kAhead < C) prefetch_bytes(src + kAhead * cells, bytes, false);
      for (int64_t j = 0; j < nv; ++j) g[j * ld + c] = src[j];
    }
    for (int64_t j = 0; j < nv; ++j) {
      const int64_t v = b * cells + v0 + j;
      for (int64_t k = off[v]; k < off[v + 1]; ++k) visit(pt[k], g.data() + j * ld);
    }
  });
}

void save_csr(torch::autograd::AutogradContext* ctx, const VoxelCsr& csr,
              std::vector<at::Tensor> extra, int64_t batch, int64_t cells) {
  extra.insert(extra.begin(), {csr.offset, csr.point});
  ctx->save_for_backward(extra);
  ctx->saved_data["batch"] = batch;
  ctx->saved_data["cells"] = cells;
}

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

struct BevPoolFunction : torch::autograd::Function<BevPoolFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& features,
                            const at::Tensor& voxel_ids, int64_t batch, int64_t cells) {
    const at::Tensor f = features.contiguous();
    const int64_t N = f.size(0), C = f.size(1);
    const VoxelCsr csr = build_voxel_csr(voxel_ids.contiguous(), batch * cells);
    save_csr(ctx, csr, {}, batch, cells);
    ctx->saved_data["points"] = N;
    at::Tensor out = at::empty({batch, C, cells}, f.options());
    AT_DISPATCH_FLOATING_TYPES(f.scalar_type(), "bev_pool_fast_forward", [&] {
      const scalar_t* fp = f.data_ptr<scalar_t>();
      pool_forward<scalar_t>(
          csr, batch, cells, C, [&](int64_t n) { return std::make_pair(fp + n * C, scalar_t(1)); },
          out.data_ptr<scalar_t>());
    });
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const VoxelCsr csr{saved[0], saved[1]};
    const int64_t batch = ctx->saved_data["batch"].toInt();
    const int64_t cells = ctx->saved_data["cells"].toInt();
    const int64_t N = ctx->saved_data["points"].toInt();
    const at::Tensor g = grad_outputs[0].contiguous();
    const int64_t C = g.size(1);
    // Dropped points get zero rows; kept rows are overwritten below.
    at::Tensor grad_features =
        csr.point.size(0) == N ? at::empty({N, C}, g.options()) : at::zeros({N, C}, g.options());
    AT_DISPATCH_FLOATING_TYPES(g.scalar_type(), "bev_pool_fast_backward", [&] {
      scalar_t* gf = grad_features.data_ptr<scalar_t>();
      for_each_point_grad<scalar_t>(csr, batch, cells, C, g.data_ptr<scalar_t>(),
                                    [&](int64_t n, const scalar_t* row) {
                                      scalar_t* dst = gf + n * C;
                                      for (int64_t c = 0; c < C; ++c) dst[c] = row[c];
                                    });
    });
    return {grad_features, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

/// Point n of bev_pool_depth is (m, d, pixel) with n = (m·D + d)·hw + pixel;
/// its context row is ctx_cl[m·hw + pixel] (channel-last context).
struct DepthPointIndex {
  int64_t D, hw;
  int64_t context_row(int64_t n) const { return (n / (D * hw)) * hw + n % hw; }
};

template <typename scalar_t>
void depth_context_backward(const VoxelCsr& csr, int64_t batch, int64_t cells,
                            const DepthPointIndex& ix, const at::Tensor& depth,
                            const at::Tensor& ctx_cl, const at::Tensor& g, at::Tensor& grad_depth,
                            at::Tensor& grad_context) {
  const int64_t C = g.size(1), M = depth.size(0);
  const scalar_t* dp = depth.data_ptr<scalar_t>();
  const scalar_t* cp = ctx_cl.data_ptr<scalar_t>();
  const scalar_t* gp = g.data_ptr<scalar_t>();
  scalar_t* gd = grad_depth.data_ptr<scalar_t>();
  for_each_point_grad<scalar_t>(csr, batch, cells, C, gp, [&](int64_t n, const scalar_t* row) {
    gd[n] = dot<scalar_t>(row, cp + ix.context_row(n) * C, C);
  });
  // Context gradient, channel by channel: the kept points in CSR order with
  // their voxel, depth value and context row, gathered once.
  const int64_t K = csr.point.size(0);
  const int64_t* off = csr.offset.data_ptr<int64_t>();
  const int64_t* pt = csr.point.data_ptr<int64_t>();
  std::vector<int64_t> voxel(static_cast<size_t>(K)), target(static_cast<size_t>(K));
  std::vector<scalar_t> weight(static_cast<size_t>(K));
  at::parallel_for(0, batch * cells, 4096, [&](int64_t begin, int64_t end) {
    for (int64_t v = begin; v < end; ++v) {
      for (int64_t k = off[v]; k < off[v + 1]; ++k) {
        const int64_t r = ix.context_row(pt[k]);  // m·hw + pixel
        voxel[k] = (v / cells) * C * cells + v % cells;
        target[k] = (r / ix.hw) * C * ix.hw + r % ix.hw;
        weight[k] = dp[pt[k]];
      }
    }
  });
  // Blocks of kChannelBlock channels share one walk over the index arrays;
  // per channel the gradient row is read in voxel order (sequentially).
  constexpr int64_t kChannelBlock = 8;
  scalar_t* gc = grad_context.data_ptr<scalar_t>();  // [M, C, hw]
  const int64_t blocks = (C + kChannelBlock - 1) / kChannelBlock;
  at::parallel_for(0, blocks, 1, [&](int64_t begin, int64_t end) {
    const int64_t* __restrict__ vox = voxel.data();
    const int64_t* __restrict__ tgt = target.data();
    const scalar_t* __restrict__ wt = weight.data();
    for (int64_t blk = begin; blk < end; ++blk) {
      const int64_t c0 = blk * kChannelBlock, nc = std::min(kChannelBlock, C - c0);
      for (int64_t m = 0; m < M; ++m) {
        for (int64_t c = c0; c < c0 + nc; ++c) {
          scalar_t* dst = gc + (m * C + c) * ix.hw;
          for (int64_t i = 0; i < ix.hw; ++i) dst[i] = 0;
        }
      }
      const scalar_t* __restrict__ gcol = gp + c0 * cells;
      scalar_t* __restrict__ gcc = gc + c0 * ix.hw;
      const int64_t hw = ix.hw;
      if (nc == kChannelBlock) {
        for (int64_t k = 0; k < K; ++k) {
          const scalar_t w = wt[k];
          const scalar_t* src = gcol + vox[k];
          scalar_t* dst = gcc + tgt[k];
          for (int64_t c = 0; c < kChannelBlock; ++c) dst[c * hw] += w * src[c * cells];
        }
      } else {
        for (int64_t k = 0; k < K; ++k) {
          for (int64_t c = 0; c < nc; ++c) gcc[tgt[k] + c * hw] += wt[k] * gcol[vox[k] + c * cells];
        }
      }
    }
  });
}

struct BevPoolDepthFunction : torch::autograd::Function<BevPoolDepthFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& depth,
                            const at::Tensor& context, const at::Tensor& voxel_ids, int64_t batch,
                            int64_t cells) {
    const at::Tensor d = depth.contiguous();
    const int64_t M = d.size(0), D = d.size(1), C = context.size(1);
    const DepthPointIndex ix{D, d.size(2) * d.size(3)};
    const at::Tensor ctx_cl = context.reshape({M, C, ix.hw}).transpose(1, 2).contiguous();
    const VoxelCsr csr = build_voxel_csr(voxel_ids.contiguous(), batch * cells);
    save_csr(ctx, csr, {d, ctx_cl}, batch, cells);
    ctx->saved_data["context_sizes"] = context.sizes().vec();
    at::Tensor out = at::empty({batch, C, cells}, d.options());
    AT_DISPATCH_FLOATING_TYPES(d.scalar_type(), "bev_pool_depth_fast_forward", [&] {
      const scalar_t* dp = d.data_ptr<scalar_t>();
      const scalar_t* cp = ctx_cl.data_ptr<scalar_t>();
      pool_forward<scalar_t>(
          csr, batch, cells, C,
          [&](int64_t n) { return std::make_pair(cp + ix.context_row(n) * C, dp[n]); },
          out.data_ptr<scalar_t>());
    });
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const VoxelCsr csr{saved[0], saved[1]};
    const at::Tensor& d = saved[2];
    const at::Tensor& ctx_cl = saved[3];
    const int64_t batch = ctx->saved_data["batch"].toInt();
    const int64_t cells = ctx->saved_data["cells"].toInt();
    const at::Tensor g = grad_outputs[0].contiguous();
    const DepthPointIndex ix{d.size(1), d.size(2) * d.size(3)};
    at::Tensor grad_depth = at::zeros_like(d);
    at::Tensor grad_context =
        at::empty(ctx->saved_data["context_sizes"].toIntVector(), g.options());
    AT_DISPATCH_FLOATING_TYPES(g.scalar_type(), "bev_pool_depth_fast_backward", [&] {
      depth_context_backward<scalar_t>(csr, batch, cells, ix, d, ctx_cl, g, grad_depth,
                                       grad_context);
    });
    return {grad_depth, grad_context, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

at::Tensor bev_pool_fast(const at::Tensor& features, const at::Tensor& voxel_ids, int64_t batch,
                         int64_t cells) {
  RECORD_FUNCTION("dtcl::bev_pool", std::vector<c10::IValue>({features, voxel_ids}));
  return BevPoolFunction::apply(features, voxel_ids, batch, cells);
}

at::Tensor bev_pool_depth_fast(const at::Tensor& depth, const at::Tensor& context,
                               const at::Tensor& voxel_ids, int64_t batch, int64_t cells) {
  RECORD_FUNCTION("dtcl::bev_pool_depth", std::vector<c10::IValue>({depth, context, voxel_ids}));
  return BevPoolDepthFunction::apply(depth, context, voxel_ids, batch, cells);
}

}  // namespace dtcl::ops::detail
