// SegHead: MapTRv2's auxiliary segmentation head (maptrv2_head.py
// `seg_head` / `pv_seg_head`): Conv3x3(C → C, no bias) → ReLU →
// Conv1x1(C → classes, bias), PyTorch's default Conv2d initialisation (the
// head's init_weights leaves both untouched). The BEV head reads the BEV
// features, the perspective head the last FPN level of every camera; both
// are training-only outputs (DTCLMapper runs them only in training mode).
//
//   SegHead h = register_module("seg_head", SegHead(SegHeadOptions(256, 1)));
//   torch::Tensor logits = h(bev);   // [B, 256, H, W] → [B, 1, H, W]
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/any.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

#include "models/conv2d.h"

namespace dtcl::models {

struct SegHeadOptions {
  SegHeadOptions(int64_t channels, int64_t classes) : channels_(channels), classes_(classes) {}
  /// Input and hidden channels (model.embed_dims).
  TORCH_ARG(int64_t, channels);
  /// Output logits (model.aux_seg.classes).
  TORCH_ARG(int64_t, classes);
};

class SegHeadImpl : public torch::nn::Module {
 public:
  explicit SegHeadImpl(const SegHeadOptions& options);
  /// x float [B, C, H, W] → logits float [B, classes, H, W] (same H, W).
  torch::Tensor forward(const torch::Tensor& x);

  Conv2d conv1{nullptr};             ///< 3x3, padding 1, no bias (MapTRv2 index 0)
  torch::nn::Conv2d conv2{nullptr};  ///< 1x1 with bias (MapTRv2 index 2)

 private:
  SegHeadOptions options_;
};
TORCH_MODULE(SegHead);

}  // namespace dtcl::models
