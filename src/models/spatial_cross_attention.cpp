#include "models/spatial_cross_attention.h"

#include <algorithm>

#include "core/geometry/range_tensor.h"

#include "models/blocks.h"
#include "models/deformable_attention.h"
#include "ops/gkt_sample.h"
#include "ops/ms_deform_attn.h"

namespace dtcl::models {

namespace nn = torch::nn;

namespace {

/// The queries each camera sees, as MapTR's SpatialCrossAttention rebatches
/// them: per (sample, camera) the indices of the queries with hit set, in
/// order, padded to the longest list S (at least 1).
struct CameraQueries {
  torch::Tensor index;       ///< int64 [B, N, S]: query index of each slot (padding: any)
  torch::Tensor flat_query;  ///< int64 [B, N, S]: b·Q + index (rows of a [B·Q, ...] tensor)
  torch::Tensor valid;       ///< float [B, N, S]: 1 for a real slot, 0 for padding
};

CameraQueries camera_queries(const torch::Tensor& hit /*bool [B, N, Q]*/) {
  const int64_t B = hit.size(0), N = hit.size(1), Q = hit.size(2);
  const auto counts = hit.sum(-1);  // int64 [B, N]
  const int64_t S = std::max<int64_t>(Q > 0 ? counts.max().item<int64_t>() : 0, 1);
  // A stable sort of "not hit" lists each camera's hit queries first, in order.
  const auto order = std::get<1>(
      torch::sort(hit.logical_not().to(torch::kInt), /*stable=*/true, /*dim=*/-1, false));
  CameraQueries cq;
  cq.index = Q >= S ? order.narrow(-1, 0, S) : torch::zeros({B, N, S}, counts.options());
  cq.flat_query = cq.index + (torch::arange(B, counts.options()) * Q).view({B, 1, 1});
  cq.valid =
      (torch::arange(S, counts.options()).view({1, 1, S}) < counts.unsqueeze(-1)).to(torch::kFloat);
  return cq;
}

/// Per-slot rows of `t`: t [B, Q, ...] (per_camera false: the same for every
/// camera) or [B, N, Q, ...] (per_camera true) → [B, N, S, ...].
torch::Tensor gather_queries(const torch::Tensor& t, const CameraQueries& cq, bool per_camera) {
  const int64_t B = cq.index.size(0), N = cq.index.size(1), S = cq.index.size(2);
  const int64_t Q = t.size(per_camera ? 2 : 1);
  auto rows = per_camera ? cq.index + (torch::arange(B * N, cq.index.options()) * Q).view({B, N, 1})
                         : cq.flat_query;
  std::vector<int64_t> shape{B, N, S};
  const auto rest = t.sizes().slice(per_camera ? 3 : 2);
  shape.insert(shape.end(), rest.begin(), rest.end());
  return t.numel() == 0 ? torch::zeros(shape, t.options())
                        : t.reshape({per_camera ? B * N * Q : B * Q, -1})
                              .index_select(0, rows.flatten())
                              .reshape(shape);
}

}  // namespace

torch::Tensor pillar_anchors(int64_t bev_h, int64_t bev_w, int64_t num_z,
                             const std::vector<double>& pc, const std::vector<double>& zr,
                             const torch::TensorOptions& o) {
  auto xy = bev_cell_centres(bev_h, bev_w, o);  // [Q, 2] normalised
  const auto m = denormalize_points(xy, Range2d::from_pc_range(pc));
  auto x = m.select(1, 0);
  auto y = m.select(1, 1);
  auto z = (torch::arange(num_z, o) + 0.5) / static_cast<double>(num_z) * (zr[1] - zr[0]) + zr[0];
  const int64_t Q = xy.size(0);
  return torch::stack({x.reshape({Q, 1}).expand({Q, num_z}), y.reshape({Q, 1}).expand({Q, num_z}),
                       z.reshape({1, num_z}).expand({Q, num_z})},
                      -1);
}

PillarProjection project_pillars(const torch::Tensor& anchors, const torch::Tensor& model2img,
                                 int64_t img_h, int64_t img_w) {
  TORCH_CHECK(anchors.dim() == 3 && anchors.size(2) == 3,
              "project_pillars: expected anchors [Q, Z, 3], got ", anchors.sizes());
  TORCH_CHECK(model2img.dim() == 4 && model2img.size(2) == 4 && model2img.size(3) == 4,
              "project_pillars: expected model2img [B, N, 4, 4], got ", model2img.sizes());
  const int64_t Q = anchors.size(0), Z = anchors.size(1);
  auto hom = torch::cat({anchors, torch::ones({Q, Z, 1}, anchors.options())}, -1);  // [Q,Z,4]
  auto m = model2img.to(anchors.scalar_type());
  // [B, N, 4, 4] x [Q·Z, 4]ᵀ → [B, N, Q, Z, 4]
  auto p = torch::matmul(m.unsqueeze(2), hom.reshape({1, 1, Q * Z, 4, 1})).squeeze(-1);
  p = p.reshape({m.size(0), m.size(1), Q, Z, 4});
  const double eps = 1e-5;
  auto depth = p.select(-1, 2);
  auto front = depth > eps;
  auto uv = p.narrow(-1, 0, 2) / depth.clamp_min(eps).unsqueeze(-1);
  auto size = torch::tensor({static_cast<double>(img_w), static_cast<double>(img_h)}, uv.options());
  uv = uv / size;
  auto inside = front & (uv.select(-1, 0) > 0) & (uv.select(-1, 0) < 1) & (uv.select(-1, 1) > 0) &
                (uv.select(-1, 1) < 1);
  // Far-away or behind-camera anchors may project to huge values; they are
  // masked out, but the kernels need finite coordinates.
  uv = torch::where(front.unsqueeze(-1), uv, torch::full_like(uv, -2.0)).clamp(-2.0, 3.0);
  return {uv, inside.any(-1)};
}

SpatialCrossAttentionImpl::SpatialCrossAttentionImpl(const SpatialCrossAttentionOptions& o)
    : options_(o) {
  const int64_t C = o.embed_dims(), Z = o.num_anchors(), L = o.num_levels();
  if (o.kind() == SamplingKind::kGkt) {
    TORCH_CHECK(C % Z == 0, "SpatialCrossAttention: embed_dims ", C,
                " not divisible by the anchors (GKT heads) ", Z);
    // No sampling offsets: the taps sit at fixed kernel positions.
    register_projections(C, 0, Z * L * o.kernel_h() * o.kernel_w(), C, /*output_proj=*/true,
                         o.dropout());
  } else {
    TORCH_CHECK(C % o.num_heads() == 0 && o.num_points() % Z == 0,
                "SpatialCrossAttention: bad deformable heads / points ", o.num_heads(), " / ",
                o.num_points());
    const int64_t hlp = o.num_heads() * L * o.num_points();
    register_projections(C, hlp * 2, hlp, C, /*output_proj=*/true, o.dropout());
  }
  reset_parameters();
}

void SpatialCrossAttentionImpl::reset_parameters() {
  torch::NoGradGuard ng;
  // model.md §3.2: GKT's zero init is overwritten by the transformer's xavier
  // pass; the deformable variant keeps mmcv's circle / zero init.
  // NOTE: the xavier draw comes first for both variants (the deformable one
  // then zeroes it): it is part of the RNG stream of every seeded model.
  nn::init::xavier_uniform_(attention_weights->weight);
  nn::init::zeros_(attention_weights->bias);
  init_deform_attention(sampling_offsets, attention_weights, options_.num_heads(),
                        options_.num_levels(), options_.num_points(), {&value_proj, &out_proj});
}

torch::Tensor SpatialCrossAttentionImpl::forward(const torch::Tensor& query,
                                                 const torch::Tensor& value,
                                                 const torch::Tensor& spatial_shapes,
                                                 const torch::Tensor& level_start_index,
                                                 const PillarProjection& proj) {
  const auto& o = options_;
  const int64_t B = query.size(0), Q = query.size(1), C = o.embed_dims();
  const int64_t N = proj.uv.size(1), Z = o.num_anchors(), L = o.num_levels();
  TORCH_CHECK(proj.uv.size(0) == B && proj.uv.size(2) == Q && proj.uv.size(3) == Z,
              "SpatialCrossAttention: projection ", proj.uv.sizes(), " does not match query ",
              query.sizes(), " and ", Z, " anchors");
  TORCH_CHECK(value.dim() == 3 && value.size(0) == B * N && value.size(2) == C,
              "SpatialCrossAttention: expected value [", B * N, ", S, ", C, "], got ",
              value.sizes());
  // MapTR's rebatching: each camera attends only with the queries whose
  // pillar it sees, padded to the longest such list (the padded slots carry
  // zero weight and add nothing back).
  const CameraQueries cq = camera_queries(proj.hit);
  const int64_t S = cq.index.size(2);
  torch::Tensor out;
  if (o.kind() == SamplingKind::kGkt) {
    const int64_t K = o.kernel_h() * o.kernel_w();
    auto v = value_proj(value).reshape({B * N, value.size(1), Z, C / Z});
    auto w = softmax_last(attention_weights(query).reshape({B, Q, Z, L, K}));
    w = gather_queries(w, cq, /*per_camera=*/false) *
        cq.valid.to(w.scalar_type()).view({B, N, S, 1, 1, 1});
    auto ref = gather_queries(proj.uv, cq, /*per_camera=*/true);
    out = ops::gkt_sample(v, spatial_shapes, level_start_index, ref.reshape({B * N, S, Z, 2}),
                          w.reshape({B * N, S, Z, L, K}),
                          ops::GktKernelSize{o.kernel_h(), o.kernel_w()}, o.impl());
  } else {
    const int64_t H = o.num_heads(), P = o.num_points();
    auto offsets = gather_queries(sampling_offsets(query).reshape({B, Q, H, L, Z, P / Z, 2}), cq,
                                  /*per_camera=*/false);
    auto w = softmax_last(attention_weights(query).reshape({B, Q, H, L * P}));
    w = gather_queries(w, cq, /*per_camera=*/false) *
        cq.valid.to(w.scalar_type()).view({B, N, S, 1, 1});
    auto wh = torch::stack({spatial_shapes.select(1, 1), spatial_shapes.select(1, 0)}, -1)
                  .to(query.options())
                  .reshape({1, 1, 1, 1, L, 1, 1, 2});
    auto uv = gather_queries(proj.uv, cq, /*per_camera=*/true);
    auto loc = uv.reshape({B, N, S, 1, 1, Z, 1, 2}) + offsets / wh;
    auto v = value_proj(value).reshape({B * N, value.size(1), H, C / H});
    out = ops::ms_deform_attn(v, spatial_shapes, level_start_index,
                              loc.reshape({B * N, S, H, L, P, 2}), w.reshape({B * N, S, H, L, P}),
                              o.impl());
  }
  // Each slot's output back to its query, summed over the cameras.
  auto summed = torch::zeros({B * Q, C}, out.options())
                    .index_add(0, cq.flat_query.flatten(), out.reshape({B * N * S, C}))
                    .reshape({B, Q, C});
  auto count = proj.hit.to(out.scalar_type()).sum(1).unsqueeze(-1).clamp_min(1.0);  // [B, Q, 1]
  return query + drop(out_proj(summed / count));
}

}  // namespace dtcl::models
