#include "data/lidar_sweep.h"

#include "core/error.h"
#include "data/av2/av2_log.h"

namespace dtcl::data {

std::vector<pipeline::LidarPoint> read_lidar_sweep(const FrameInfo& frame) {
  switch (frame.lidar_format) {
    case LidarFormat::kNuscPcdBin: return pipeline::read_pcd_bin(frame.lidar_path);
    case LidarFormat::kAv2Feather: {
      const av2::LidarSweep s = av2::read_sweep(frame.lidar_path);
      std::vector<pipeline::LidarPoint> pts(s.xyz.size() / 3);
      for (size_t i = 0; i < pts.size(); ++i) {
        const float intensity = i < s.intensity.size() ? static_cast<float>(s.intensity[i]) : 0.0f;
        pts[i] = {s.xyz[3 * i], s.xyz[3 * i + 1], s.xyz[3 * i + 2], intensity, 0.0f};
      }
      return pts;
    }
    case LidarFormat::kNone: break;
  }
  throw Error(ErrorKind::kData, frame.token,
              "the frame has no LiDAR sweep, which data.depth needs (set data.depth: false, or "
              "use a dataset with LIDAR_TOP / lidar sweeps)");
}

}  // namespace dtcl::data
