// One picture of a sample: the vectors projected onto its surround cameras
// (vis/camera_overlay.h) beside the BEV of the predictions and the GT
// (vis/bev_render.h), the cameras scaled to the BEV's height. The frame of
// `dtcl infer` pictures and of `dtcl vis --scene --video`.
//
//   cv::Mat img = dtcl::vis::draw_sample_panel(sample.current, preds, &sample.gt,
//                                              BevView::from_range(cfg.data.pc_range), 0.3);
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/polyline.h"
#include "data/sample.h"
#include "vis/bev_render.h"

namespace dtcl::vis {

/// Cameras (predictions of score >= score_thr drawn at the frame's ground
/// height, vis::ground_height) | BEV prediction | BEV GT. `gts` null: no
/// GT panel (raw inputs).
cv::Mat draw_sample_panel(const data::FrameInfo& frame, const std::vector<ScoredInstance>& preds,
                          const std::vector<MapInstance>* gts, const BevView& view,
                          double score_thr);

}  // namespace dtcl::vis
