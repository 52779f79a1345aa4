// C-mAP of a model's predictions (eval/consistency/cmap.h): the samples
// with their scenes and poses, laid out on MapTracker's canvas for the
// config's range. Predictions are tracked by C-mAP's own linking (our models
// give no identities); stream them (predict/stream.h) so the frames are the
// model's as it runs on a drive.
//
//   SplitPredictions p = predict_stream(model, *ds, cfg.data, device);
//   ConsistencyScore c = evaluate_consistency(p, cfg.data);
//   std::cout << eval::format_cmap_table(c.result);
#pragma once

#include <vector>

#include "data/data_config.h"
#include "eval/consistency/cmap.h"
#include "predict/predict.h"

namespace dtcl::predict {

/// C-mAP's options and result.
struct ConsistencyScore {
  eval::CmapOptions options;
  eval::CmapResult result;
};

/// One C-mAP sample per prediction (token, scene and pose, GT, predictions;
/// no identities), in the order of `p`.
std::vector<eval::CmapSample> cmap_samples(const SplitPredictions& p);

/// C-mAP of `p` with `options` (MapTracker's constants; its thresholds,
/// score threshold and threads are kept), the class names set to
/// data.classes and the canvas laid out for data.pc_range.
ConsistencyScore evaluate_consistency(const SplitPredictions& p, const data::DataConfig& data,
                                      eval::CmapOptions options = {});

}  // namespace dtcl::predict
