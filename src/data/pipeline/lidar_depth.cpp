#include "data/pipeline/lidar_depth.h"

#include <cmath>
#include <cstring>
#include <fstream>

#include "core/error.h"

namespace dtcl::data::pipeline {

std::vector<LidarPoint> read_pcd_bin(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  DTCL_CHECK(in.good(), ErrorKind::kData, path, "LiDAR sweep not found");
  const std::streamsize size = in.tellg();
  DTCL_CHECK(size % 20 == 0, ErrorKind::kData, path, "size ", size,
             " bytes is not a multiple of 20 (5 float32 per point)");
  in.seekg(0);
  std::vector<LidarPoint> pts(static_cast<size_t>(size / 20));
  in.read(reinterpret_cast<char*>(pts.data()), size);
  DTCL_CHECK(in.good() || size == 0, ErrorKind::kData, path, "read failed");
  return pts;
}

int depth_map(const std::vector<LidarPoint>& points, const Eigen::Matrix4d& model2img, int height,
              int width, double min_depth, double max_depth, float* out) {
  std::memset(out, 0, sizeof(float) * static_cast<size_t>(height) * static_cast<size_t>(width));
  int set = 0;
  for (const LidarPoint& p : points) {
    const Eigen::Vector4d q = model2img * Eigen::Vector4d(p[0], p[1], p[2], 1.0);
    const double d = q[2];
    if (!(d >= min_depth && d < max_depth)) continue;
    const double u = std::nearbyint(q[0] / d), v = std::nearbyint(q[1] / d);
    if (u < 0 || v < 0 || u >= width || v >= height) continue;
    float& px = out[static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u)];
    if (px == 0.0f) {
      px = static_cast<float>(d);
      ++set;
    } else if (d < px) {
      px = static_cast<float>(d);
    }
  }
  return set;
}

}  // namespace dtcl::data::pipeline
