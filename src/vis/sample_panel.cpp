#include "vis/sample_panel.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "vis/camera_overlay.h"

namespace dtcl::vis {

cv::Mat draw_sample_panel(const data::FrameInfo& frame, const std::vector<ScoredInstance>& preds,
                          const std::vector<MapInstance>* gts, const BevView& view,
                          double score_thr) {
  const cv::Mat bev = gts ? draw_pred_beside_gt(preds, *gts, view, score_thr)
                          : draw_bev(preds, view, score_thr, "prediction");
  cv::Mat cams = draw_on_cameras(frame, preds, ground_height(frame), score_thr);
  const int w = std::max(1, cams.cols * bev.rows / std::max(1, cams.rows));
  cv::resize(cams, cams, cv::Size(w, bev.rows), 0, 0, cv::INTER_AREA);
  cv::Mat out;
  cv::hconcat(cams, bev, out);
  return out;
}

}  // namespace dtcl::vis
