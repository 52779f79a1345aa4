// LiDAR sweeps and per-camera depth targets for LSS depth supervision
// (data.md §1.6, MapTRv2 `CustomPointToMultiViewDepth`). Plain C++.
//
//   auto pts = read_pcd_bin(frame.lidar_path);           // x y z i ring
//   depth_map(pts, P_img, H, W, 1.0, 35.0, out.data());  // P_img: model → pixels
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace dtcl::data::pipeline {

/// One LIDAR_TOP return: x, y, z (m, sensor frame), intensity, ring.
using LidarPoint = std::array<float, 5>;

/// Reads a headerless little-endian float32 `.pcd.bin` with 5 values per
/// point. Throws dtcl::Error(kData, path, ...) for a missing file or a size
/// that is not a multiple of 20 bytes.
std::vector<LidarPoint> read_pcd_bin(const std::string& path);

/// Projects points (x, y, z in the model frame) with the 4×4 `model2img`
/// (pixels of the output image), rounds to pixels (half to even, as
/// torch.round), keeps min_depth <= depth < max_depth inside the
/// width × height image and writes the **nearest** depth per pixel into
/// `out` (float32 [height, width], 0 = no return). Returns the number of
/// pixels set.
int depth_map(const std::vector<LidarPoint>& points, const Eigen::Matrix4d& model2img, int height,
              int width, double min_depth, double max_depth, float* out);

}  // namespace dtcl::data::pipeline
