// DTCLMapper: the whole model, composed from config (models/model_config.h):
//   images → ResNet → FPN → view transformer (GKT / BEVFormer / LSS) →
//   [temporal-fusion baseline] → VPPSM (or MapTR's learned queries) →
//   decoder with per-layer heads (+ one-to-many queries in training) →
//   MapPredictions.
// The trainer runs each history frame through the same module under
// torch::NoGradGuard, then the current frame with gradients.
//
//   auto model = build_model(cfg.model, data::model_data_spec(cfg.data));
//   MapPredictions p = model->forward(batch.current, {});
//   auto maps = decode_predictions(p, cfg.data.pc_range);   // per sample
#pragma once

#include <torch/torch.h>

#include <vector>

#include "core/geometry/polyline.h"
#include "data/batch.h"
#include "data/model_data_spec.h"
#include "models/bev_former_encoder.h"
#include "models/camera_inputs.h"
#include "models/fpn.h"
#include "models/grid_mask.h"
#include "models/linear.h"
#include "models/lss.h"
#include "models/map_decoder.h"
#include "models/map_predictions.h"
#include "models/model_config.h"
#include "models/resnet.h"
#include "models/seg_head.h"
#include "models/temporal_fusion.h"
#include "models/vppsm.h"
#include "ops/conv2d.h"

namespace dtcl::models {

struct ForwardOptions {
  /// Previous frame's BEV [B, C, H, W] for the temporal-fusion baselines
  /// (ignored when model.fusion.kind is none; undefined = scene start).
  torch::Tensor prev_bev;
  /// float [B, 3, 3] SE(2) previous model frame → current model frame.
  torch::Tensor prev2current;
  /// Run the one-to-many queries: -1 = when training() (default), 0 / 1 force.
  int one_to_many = -1;
  /// Seeds this forward's GridMask draw (training with model.grid_mask on).
  uint64_t augment_seed = 0;
  /// Keep the images the backbone receives (after GridMask) in
  /// MapPredictions::backbone_images (a step record).
  bool keep_backbone_input = false;
  /// Autocast the backbone and the neck only, their features back to fp32
  /// for the rest (MapTR's fp16 scope): float16 on CUDA (train.amp with
  /// amp_scope backbone_neck), bfloat16 on a CPU (train.precision bf16).
  /// History frames run with the current frame's setting.
  bool autocast_backbone = false;
  /// How the 3×3 convolutions run (ops/conv2d.h): kWinograd in training
  /// (train.conv_algorithm), kDirect elsewhere. History frames run with the
  /// current frame's setting.
  ops::ConvAlgorithm conv_algorithm = ops::ConvAlgorithm::kDirect;
};

/// The `model:` section this model is built from and the facts of the data
/// it is built for. Each module takes its options from its own part of the
/// section (ResNetOptions::from(model.backbone), LssOptions::from(
/// model.view_transformer.lss, ...), ...).
struct DTCLMapperOptions {
  DTCLMapperOptions(ModelConfig model, data::ModelDataSpec data)
      : model_(std::move(model)), data_(std::move(data)) {}
  TORCH_ARG(ModelConfig, model);
  /// Model-frame range, class count, BEV grid (data.bev_h × data.bev_w) and
  /// cameras (the BEVFormer encoder's camera embeddings).
  TORCH_ARG(data::ModelDataSpec, data);
};

class DTCLMapperImpl : public torch::nn::Module {
 public:
  explicit DTCLMapperImpl(const DTCLMapperOptions& options);
  /// cams: images [B, N, 3, H, W] plus the matrices the view transformer
  /// needs (model2img for gkt / bevformer; intrinsics, cam2model, img_aug for
  /// lss) and can_bus [B, 18] (gkt / bevformer with use_can_bus).
  MapPredictions forward(const CameraInputs& cams, const ForwardOptions& opts = {});
  /// The sensor inputs of a loaded frame (CameraInputs::of).
  MapPredictions forward(const data::FrameBatch& frame, const ForwardOptions& opts = {}) {
    return forward(CameraInputs::of(frame), opts);
  }
  const DTCLMapperOptions& options() const { return options_; }

  ResNet backbone{nullptr};
  Fpn neck{nullptr};
  BevFormerEncoder encoder{nullptr};
  Lss lss{nullptr};
  TemporalFusion fusion{nullptr};
  Vppsm vppsm{nullptr};
  /// MapTR queries (VPPSM off): instance and point embeddings of 2C, and the
  /// reference-point Linear.
  torch::nn::Embedding instance_embedding{nullptr}, pts_embedding{nullptr};
  Linear reference_points{nullptr};
  /// VPPSM content queries, one per point query (o2o then o2m).
  torch::nn::Embedding query_embedding{nullptr};
  MapDecoder decoder{nullptr};
  /// MapTRv2's auxiliary heads (model.aux_seg.bev / .pv), training only.
  SegHead seg_head{nullptr}, pv_seg_head{nullptr};

 private:
  /// The view transformer of model.view_transformer.kind (lss or encoder).
  void register_view_transformer();
  /// The queries: VPPSM and its content embedding, or MapTR's learned ones.
  void register_queries();

  DTCLMapperOptions options_;
};
TORCH_MODULE(DTCLMapper);

/// Builds the model of `model` for the data of `data` (pc_range, class count,
/// bev_h × bev_w, cameras: data::model_data_spec of the config), randomly
/// initialised (training loads model.backbone.pretrained: models/pretrained.h).
/// Throws dtcl::Error(kConfig) for a BEV too small for the VPPSM top-k.
DTCLMapper build_model(const ModelConfig& model, const data::ModelDataSpec& data);

/// Number of parameters (all, and those with requires_grad).
std::pair<int64_t, int64_t> count_parameters(const torch::nn::Module& m);

/// model.md §11: sigmoid of the last layer's one-to-one logits, top
/// `max_instances` over query × class (no score threshold), label = idx mod
/// C, points denormalised to metres over pc_range. One vector per sample,
/// in descending score.
std::vector<std::vector<ScoredInstance>> decode_predictions(const MapPredictions& pred,
                                                            const std::vector<double>& pc_range,
                                                            int64_t max_instances = 50);

}  // namespace dtcl::models
