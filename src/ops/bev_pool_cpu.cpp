// Fast CPU kernel of BEV pooling: a stable sort by voxel id, then a segment
// sum per run of equal ids in parallel. Because the sort is stable, every
// voxel sums its points in their input order, exactly as index_add does, so
// fast and reference agree bit for bit. The sums go to a channel-last grid
// (contiguous row writes) that is transposed once at the end.
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include <vector>

#include "ops/detail/kernels.h"
#include "ops/detail/vec.h"

namespace dtcl::ops::detail {
namespace {

template <typename scalar_t>
void segment_sum(const at::Tensor& features, const at::Tensor& sorted_ids, const at::Tensor& order,
                 at::Tensor& grid_cl) {
  const int64_t N = features.size(0), C = features.size(1);
  const int64_t* id = sorted_ids.data_ptr<int64_t>();
  const int64_t* perm = order.data_ptr<int64_t>();
  // Dropped points (id −1) sort first.
  int64_t first = 0;
  while (first < N && id[first] < 0) ++first;
  std::vector<int64_t> seg;
  for (int64_t i = first; i < N; ++i) {
    if (i == first || id[i] != id[i - 1]) seg.push_back(i);
  }
  const int64_t num_seg = static_cast<int64_t>(seg.size());
  seg.push_back(N);
  const scalar_t* f = features.data_ptr<scalar_t>();
  scalar_t* out = grid_cl.data_ptr<scalar_t>();
  at::parallel_for(0, num_seg, 64, [&](int64_t begin, int64_t end) {
    for (int64_t s = begin; s < end; ++s) {
      scalar_t* dst = out + id[seg[s]] * C;
      for (int64_t i = seg[s]; i < seg[s + 1]; ++i) {
        axpy<scalar_t>(scalar_t(1), f + perm[i] * C, dst, C);
      }
    }
  });
}

template <typename scalar_t>
void gather_rows(const at::Tensor& grad_cl, const at::Tensor& ids, at::Tensor& grad_features) {
  const int64_t N = grad_features.size(0), C = grad_features.size(1);
  const int64_t* id = ids.data_ptr<int64_t>();
  const scalar_t* g = grad_cl.data_ptr<scalar_t>();
  scalar_t* out = grad_features.data_ptr<scalar_t>();
  at::parallel_for(0, N, 256, [&](int64_t begin, int64_t end) {
    for (int64_t n = begin; n < end; ++n) {
      scalar_t* dst = out + n * C;
      if (id[n] < 0) {
        for (int64_t c = 0; c < C; ++c) dst[c] = 0;
        continue;
      }
      const scalar_t* src = g + id[n] * C;
      for (int64_t c = 0; c < C; ++c) dst[c] = src[c];
    }
  });
}

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

struct BevPoolFunction : torch::autograd::Function<BevPoolFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& features,
                            const at::Tensor& voxel_ids, int64_t batch, int64_t cells) {
    const at::Tensor f = features.contiguous();
    const at::Tensor ids = voxel_ids.contiguous();
    ctx->save_for_backward({ids});
    ctx->saved_data["batch"] = batch;
    ctx->saved_data["cells"] = cells;
    const int64_t C = f.size(1);
    at::Tensor grid_cl = at::zeros({batch * cells, C}, f.options());
    if (f.size(0) > 0 && C > 0) {
      const auto sorted = at::sort(ids, /*stable=*/true, /*dim=*/0, /*descending=*/false);
      const at::Tensor sorted_ids = std::get<0>(sorted).contiguous();
      const at::Tensor order = std::get<1>(sorted).contiguous();
      AT_DISPATCH_FLOATING_TYPES(f.scalar_type(), "bev_pool_fast_forward",
                                 [&] { segment_sum<scalar_t>(f, sorted_ids, order, grid_cl); });
    }
    return grid_cl.view({batch, cells, C}).permute({0, 2, 1}).contiguous();
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const at::Tensor ids = ctx->get_saved_variables()[0];
    const int64_t batch = ctx->saved_data["batch"].toInt();
    const int64_t cells = ctx->saved_data["cells"].toInt();
    const at::Tensor& g = grad_outputs[0];
    const int64_t C = g.size(1);
    const at::Tensor grad_cl = g.reshape({batch, C, cells}).permute({0, 2, 1}).contiguous();
    at::Tensor grad_features = at::empty({ids.size(0), C}, g.options());
    AT_DISPATCH_FLOATING_TYPES(g.scalar_type(), "bev_pool_fast_backward",
                               [&] { gather_rows<scalar_t>(grad_cl, ids, grad_features); });
    return {grad_features, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

at::Tensor bev_pool_fast(const at::Tensor& features, const at::Tensor& voxel_ids, int64_t batch,
                         int64_t cells) {
  return BevPoolFunction::apply(features, voxel_ids, batch, cells);
}

}  // namespace dtcl::ops::detail
