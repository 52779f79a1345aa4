// Map vectors projected onto the surround camera images: each polyline is
// placed on the ground plane (z = ground height in the model frame),
// densified so lines leaving the view or passing behind a camera are cut
// correctly, and projected with the camera's model2img (data/sample.h).
//
//   cv::Mat img = dtcl::vis::draw_on_cameras(sample.current, preds, -1.8, 0.3);
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/polyline.h"
#include "data/sample.h"

namespace dtcl::vis {

/// One camera image (read from camera.image_path; a grey canvas of the
/// camera's size when it cannot be read) with the vectors of score >=
/// score_thr drawn in class colours. `ground_z`: height of the ground plane
/// in the model frame (metres; nuScenes LIDAR_TOP is ~1.8 m above the road).
cv::Mat draw_on_camera(const data::CameraInfo& camera, const std::vector<ScoredInstance>& vectors,
                       double ground_z, double score_thr);

/// Height (metres) of the ego frame's ground plane (z_ego = 0) below the
/// model-frame origin: the ground_z to draw a frame's vectors at (nuScenes
/// LIDAR_TOP: about -1.84; a model frame equal to the ego frame: 0).
double ground_height(const data::FrameInfo& frame);

/// All cameras of a frame, in their configured order, 3 per row, each
/// scaled to `tile_width` pixels wide (0 = original size), named.
cv::Mat draw_on_cameras(const data::FrameInfo& frame, const std::vector<ScoredInstance>& vectors,
                        double ground_z, double score_thr, int tile_width = 480);

}  // namespace dtcl::vis
