// VPPSM — vector point pre-selection (paper §III-B-1, decision 3,
// model.md §5). From the BEV feature:
//   θ_p: ResNet-18 trunk (no max-pool) + Up block → F_pos [B, C, H, W];
//   θ_i: instance head → Map_inst [B, Q, H, W] (logits, supervised by the
//        discriminative loss) and a semantic head → [B, C_cls + 1, H, W];
//   H_w: optional 1×1 conv over the instance maps → W_map;
//   top-k (k = P) cells per map, normalised cell centres (u, v), ordered
//   along the instance's principal axis (or by score);
//   S_a: F_pos gathered at the selected cells; M_g: sinusoidal encoding +
//   two-layer MLP (switchable) → query_pos = S_a + M_g.
// With T > 0 a second instance head of T maps gives the one-to-many queries.
//
//   auto vppsm = Vppsm(VppsmOptions(256, 50, 20, 3));
//   VppsmOutput v = vppsm->forward(bev /*[B,C,H,W]*/, pc_range);
#pragma once

#include <torch/torch.h>

#include <vector>

#include "models/blocks.h"
#include "models/resnet.h"

namespace dtcl::models {

struct ModelConfig;

struct VppsmOptions {
  VppsmOptions(int64_t embed_dims, int64_t num_instances, int64_t num_points, int64_t num_classes)
      : embed_dims_(embed_dims),
        num_instances_(num_instances),
        num_points_(num_points),
        num_classes_(num_classes) {}
  /// The VPPSM of `model.vppsm` for the model's query layout (embed_dims,
  /// num_queries, num_points_per_line, hybrid.num_queries) and `num_classes`.
  static VppsmOptions from(const ModelConfig& model, int64_t num_classes);
  TORCH_ARG(int64_t, embed_dims);
  /// Q one-to-one instance maps.
  TORCH_ARG(int64_t, num_instances);
  /// P points selected per map.
  TORCH_ARG(int64_t, num_points);
  TORCH_ARG(int64_t, num_classes);
  /// T one-to-many instance maps (0 = none).
  TORCH_ARG(int64_t, num_o2m_instances) = 0;
  TORCH_ARG(int64_t, trunk_width) = 64;
  TORCH_ARG(int64_t, head_channels) = 128;
  TORCH_ARG(bool, position_encoding) = true;
  TORCH_ARG(bool, weight_module) = true;
  /// true: principal-axis order; false: descending score.
  TORCH_ARG(bool, principal_axis_order) = true;
};

struct VppsmSelection {
  /// The maps top-k read: H_w(maps) with the weight module, else the maps
  /// [B, I, H, W]. Top-k has no gradient, so the instance loss is applied to
  /// these too: that is what trains H_w (docs/losses.md).
  torch::Tensor scores;
  torch::Tensor reference_points;  ///< [B, I·P, 2] normalised (u, v), no gradient
  torch::Tensor query_pos;         ///< [B, I·P, C]
  torch::Tensor indices;           ///< int64 [B, I, P] flat BEV cell indices
};

struct VppsmOutput {
  VppsmSelection o2o, o2m;          ///< o2m undefined when T = 0
  torch::Tensor instance_maps;      ///< [B, Q, H, W] logits (Map_inst)
  torch::Tensor o2m_instance_maps;  ///< [B, T, H, W]; undefined when T = 0
  torch::Tensor semantic_logits;    ///< [B, C_cls + 1, H, W]
  torch::Tensor f_pos;              ///< [B, C, H, W]
};

/// The Up block: upsample `low` bilinearly (align_corners) to `high`'s size,
/// concat [high, up(low)], two conv3×3-BN-ReLU.
class VppsmUpImpl : public torch::nn::Module {
 public:
  VppsmUpImpl(int64_t in_channels, int64_t out_channels);
  torch::Tensor forward(const torch::Tensor& high, const torch::Tensor& low);
  torch::nn::Sequential conv{nullptr};
};
TORCH_MODULE(VppsmUp);

/// Top-k cells per map and their normalised centres. maps [B, I, H, W]
/// scores (any monotone scale) → indices int64 [B, I, k] (descending score)
/// and points [B, I, k, 2] (u, v) = ((col + 0.5)/W, (row + 0.5)/H).
std::pair<torch::Tensor, torch::Tensor> select_top_cells(const torch::Tensor& maps, int64_t k);

/// Permutation of the k points of each instance sorting them along the
/// principal axis of their metric positions: points [B, I, k, 2] normalised,
/// extent (x_range, y_range) metres → int64 [B, I, k].
torch::Tensor principal_axis_order(const torch::Tensor& points, double x_range, double y_range);

class VppsmImpl : public torch::nn::Module {
 public:
  explicit VppsmImpl(const VppsmOptions& options);
  /// bev [B, C, H, W]; pc_range [xmin, ymin, xmax, ymax] metres (for the
  /// isotropic principal axis).
  /// `one_to_many`: also run the one-to-many head and its selection (when
  /// the module has one); false leaves VppsmOutput::o2m undefined.
  VppsmOutput forward(const torch::Tensor& bev, const std::vector<double>& pc_range,
                      bool one_to_many = true);

  ResNet trunk{nullptr};
  VppsmUp up_inst{nullptr}, up_sem{nullptr};
  torch::nn::Sequential inst_head{nullptr}, o2m_head{nullptr}, sem_head{nullptr};
  torch::nn::Conv2d weight{nullptr}, o2m_weight{nullptr};
  Mlp pos_mlp{nullptr};

 private:
  VppsmSelection select(const torch::Tensor& maps, torch::nn::Conv2d weight,
                        const torch::Tensor& f_pos, const std::vector<double>& pc_range);
  VppsmOptions options_;
};
TORCH_MODULE(Vppsm);

}  // namespace dtcl::models
