// Streaming inference: a split predicted scene by scene, the frames of a
// scene in timestamp order (predict/stream_order.h), one frame per forward,
// as the model runs on a drive. A temporal-fusion model
// (model.fusion.kind != none) gets its previous BEV from its own forward of
// the previous frame, warped by the ego poses (the SE(2) part of previous
// model frame → current, as models::forward_with_history warps history
// frames); at a scene start nothing is carried. Other models give the
// per-frame predictions of predict_split. `dtcl eval --consistency`
// (C-mAP) and the demo's C-mAP read this order.
//
//   predict::SplitPredictions p = predict::predict_stream(model, *ds, cfg.data, device);
//
//   predict::StreamState state;                  // one frame at a time
//   models::MapPredictions out = predict::stream_step(model, inputs, frame, state);
#pragma once

#include <c10/core/Device.h>

#include <string>

#include "core/geometry/pose.h"
#include "data/batch.h"
#include "data/data_config.h"
#include "data/dataset.h"
#include "data/sample.h"
#include "models/dtcl_mapper.h"
#include "predict/predict.h"

namespace dtcl::predict {

/// What a temporal-fusion model carries from one frame to the next.
struct StreamState {
  std::string scene;   ///< the previous frame's scene
  Pose3 model2global;  ///< the previous frame's model frame → global
  /// float32 [1, C, H_bev, W_bev], the previous frame's BEV; undefined =
  /// nothing carried (before the first frame, or a model without fusion).
  at::Tensor bev;
};

/// The forward options of `frame` after `state`: the carried BEV and
/// prev2current (float32 [1, 3, 3] on `device`, SE(2) previous model frame
/// → `frame`'s) when the state holds a BEV of the same scene; none at a
/// scene start.
models::ForwardOptions stream_forward_options(const StreamState& state,
                                              const data::FrameInfo& frame,
                                              const c10::Device& device);

/// Forwards one frame (`inputs`: batch 1, on the model's device; `frame`:
/// its metadata) with what `state` carries, in the model's current mode;
/// `state` then holds this frame's scene, pose and (fusion models) BEV.
models::MapPredictions stream_step(models::DTCLMapper& model, const data::FrameBatch& inputs,
                                   const data::FrameInfo& frame, StreamState& state);

/// Streams `ds` through the model (eval mode for the call, no grad): the
/// samples in stream_order, batch 1, inputs as predict_samples collates them
/// (no history frames: the history is the model's own). Keeps the top
/// `max_instances` predictions per sample; the result lists the samples in
/// streaming order.
SplitPredictions predict_stream(models::DTCLMapper& model, const data::Dataset& ds,
                                const data::DataConfig& data, const c10::Device& device,
                                int64_t max_instances = 50);

}  // namespace dtcl::predict
