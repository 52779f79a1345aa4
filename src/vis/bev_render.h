// Bird's-eye-view pictures of map vectors: predictions beside GT in class
// colours (vis/colors.h), a score threshold, the rasterised occupancy grid,
// and temporal map merging of a scene into one global map.
//
// The view is the model frame seen from above: nuScenes LIDAR_TOP has x to
// the right and y forward, so forward is drawn up.
//
//   dtcl::vis::BevView view;                       // 30 x 60 m, 10 px/m
//   cv::Mat img = dtcl::vis::draw_pred_beside_gt(preds, gts, view, 0.3);
//   cv::imwrite("bev.png", img);
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "core/geometry/pose.h"

namespace dtcl::vis {

struct BevView {
  double x_min = -15.0, x_max = 15.0;  ///< metres, model frame
  double y_min = -30.0, y_max = 30.0;
  double px_per_m = 10.0;
  int line_px = 2;  ///< stroke width

  /// The view of a model-frame range [xmin, ymin, xmax, ymax] (the
  /// config's data.pc_range); throws dtcl::Error(kConfig) unless it has 4
  /// values with xmin < xmax and ymin < ymax.
  static BevView from_range(const std::vector<double>& pc_range, double px_per_m = 10.0);

  int width() const;
  int height() const;
  /// Model-frame point (metres) to pixel (column, row); forward is up.
  cv::Point2d to_pixel(const Point2& p) const;
};

/// One BEV panel: GT (score ignored) or predictions with score >= score_thr,
/// each in its class colour, with the ego at the centre and a title.
cv::Mat draw_bev(const std::vector<ScoredInstance>& vectors, const BevView& view, double score_thr,
                 const std::string& title);

/// Predictions (left) beside GT (right), one picture.
cv::Mat draw_pred_beside_gt(const std::vector<ScoredInstance>& preds,
                            const std::vector<MapInstance>& gts, const BevView& view,
                            double score_thr);

/// The occupancy grid of the vectors: one CV_8U mask per class (0 or 255),
/// lines drawn `view.line_px` wide, instances with score >= score_thr.
std::vector<cv::Mat> rasterize(const std::vector<ScoredInstance>& vectors, int num_classes,
                               const BevView& view, double score_thr);

/// The masks as one colour picture (class colours, black background).
cv::Mat raster_picture(const std::vector<cv::Mat>& masks);

/// One frame of a scene: its vectors in its model frame and the transform
/// model frame -> global (ego2global * model2ego).
struct SceneFrame {
  Pose3 model2global;
  std::vector<ScoredInstance> vectors;
};

/// Temporal map merging: every frame's vectors (score >= score_thr) moved
/// into the global frame through its pose and accumulated into one map; the
/// picture covers all of them (plus a margin) at `px_per_m`, drawn north up,
/// with the ego trajectory in grey. Empty input gives a 1 x 1 black image.
cv::Mat merge_scene(const std::vector<SceneFrame>& frames, double px_per_m, double score_thr);

/// Writes `frames` (same size, BGR) as a video with OpenCV's VideoWriter
/// (codec from the extension: .mp4 -> mp4v, otherwise MJPG). Throws
/// dtcl::Error(kIo, path) when no writer opens.
void write_video(const std::vector<cv::Mat>& frames, const std::string& path, double fps);

}  // namespace dtcl::vis
