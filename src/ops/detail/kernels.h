// Internal: the fast CPU kernels behind the public ops (inputs already
// checked by the public entry points). Not part of the layer's API.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

namespace dtcl::ops::detail {

/// Host copy of spatial_shapes ([L, 2]) and level_start_index ([L]).
struct LevelLayout {
  std::vector<int64_t> height, width, start;
  int64_t num_levels() const { return static_cast<int64_t>(height.size()); }
};

/// Validates spatial_shapes / level_start_index against a value of S rows
/// and returns them on the host. `op` names the op in error messages.
LevelLayout read_level_layout(const at::Tensor& spatial_shapes, const at::Tensor& level_start_index,
                              int64_t num_value_rows, const char* op);

at::Tensor ms_deform_attn_fast(const at::Tensor& value, const LevelLayout& levels,
                               const at::Tensor& sampling_locations,
                               const at::Tensor& attention_weights);

}  // namespace dtcl::ops::detail

namespace dtcl::ops::detail {

at::Tensor gkt_sample_fast(const at::Tensor& value, const LevelLayout& levels,
                           const at::Tensor& reference_points, const at::Tensor& attention_weights,
                           int64_t kernel_h, int64_t kernel_w);

}  // namespace dtcl::ops::detail

namespace dtcl::ops::detail {

/// voxel_ids int64 [N]: b·cells + (z·X + x)·Y + y, or −1 for dropped points;
/// cells = Z·X·Y. Returns [B, C, cells].
at::Tensor bev_pool_fast(const at::Tensor& features, const at::Tensor& voxel_ids, int64_t batch,
                         int64_t cells);

/// depth [M, D, h, w], context [M, C, h, w] (contiguous-able), voxel_ids
/// int64 [M·D·h·w] of the points (m, d, i, j) in that order. Returns [B, C, cells].
at::Tensor bev_pool_depth_fast(const at::Tensor& depth, const at::Tensor& context,
                               const at::Tensor& voxel_ids, int64_t batch, int64_t cells);

}  // namespace dtcl::ops::detail

namespace dtcl::ops::detail {

at::Tensor polyline_raster_fast(const at::Tensor& polylines, const at::Tensor& weights,
                                int64_t height, int64_t width, double sigma, double radius);

}  // namespace dtcl::ops::detail

namespace dtcl::ops::detail {

/// occ [N, ...] with N >= 1; returns 1 − Π_n (1 − occ[n]).
at::Tensor soft_union_fast(const at::Tensor& occ);

}  // namespace dtcl::ops::detail

namespace dtcl::ops::detail {

/// The scalars of one AdamW step (adamw_update.h), each already rounded to
/// float as ATen rounds a double scalar before its float kernel: the
/// weight-decay factor 1 − lr·wd, β1, 1 − β1, β2, 1 − β2, √(1 − β2^t), ε and
/// −lr / (1 − β1^t).
struct AdamWScalars {
  float decay, beta1, one_minus_beta1, beta2, one_minus_beta2, sqrt_bias2, eps, neg_step;
};

/// Contiguous float32 CPU tensors of one shape, updated in place.
void adamw_update_fast(const at::Tensor& param, const at::Tensor& grad, const at::Tensor& exp_avg,
                       const at::Tensor& exp_avg_sq, const AdamWScalars& s);

}  // namespace dtcl::ops::detail

namespace dtcl::ops::detail {

/// q [BH, S_q, D], k [BH, S_k, D], v [BH, S_k, Dv]; blocked bool [S_q, S_k],
/// [BH, S_q, S_k] or undefined; dropout_p in [0, 1) (0 = none); block sizes
/// 0 = chosen. Returns [BH, S_q, Dv].
at::Tensor chunked_attention_fast(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                                  const at::Tensor& blocked, double dropout_p,
                                  int64_t block_queries, int64_t block_keys);

}  // namespace dtcl::ops::detail
