// The contact sheet of one synthetic frame: the 6 camera images in the
// nuScenes viewer layout (FRONT_LEFT, FRONT, FRONT_RIGHT over BACK_LEFT,
// BACK, BACK_RIGHT) beside a bird's-eye view of the frame's ground truth
// drawn from the generator's own geometry (dividers orange, crossings blue,
// boundaries green; 30 × 60 m, lidar frame, forward up).
//
//   cv::Mat sheet = contact_sheet(world, images, lidar2global);
//   cv::imwrite("preview.png", sheet);
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/pose.h"
#include "synth/road_network.h"

namespace dtcl::synth {

/// `images` in the rig order (CAM_FRONT, _FRONT_RIGHT, _FRONT_LEFT, _BACK,
/// _BACK_LEFT, _BACK_RIGHT), all the same size, CV_8UC3.
cv::Mat contact_sheet(const World& world, const std::vector<cv::Mat>& images,
                      const Pose3& lidar2global);

/// The BEV ground-truth panel alone: `height` pixels tall, half as wide.
cv::Mat bev_panel(const World& world, const Pose3& lidar2global, int height);

}  // namespace dtcl::synth
