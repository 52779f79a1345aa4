// Writes an Argoverse 2 sensor log in the dataset's own layout (data.md
// §4.1) with the Feather writer: calibration, ego poses, lidar sweeps,
// camera JPEGs and the map JSON. Used by the synthetic world's AV2 output
// and by tests; the result is read back by Av2Log / Av2Dataset.
//
//   Av2LogWriter w(root + "/sensor/train/" + log_id);
//   w.write_calibration(calib);
//   w.write_poses(timestamps, poses);
//   w.write_sweep(t, sweep);
//   w.write_image("ring_front_center", t_cam, bgr, width, height);
//   w.write_map(json_text, "PIT");
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/pose.h"
#include "data/av2/av2_log.h"

namespace dtcl::synth {

using data::av2::Calibration;
using data::av2::LidarSweep;

class Av2LogWriter {
 public:
  /// Creates `log_dir` (its name is the log id) and its sub-directories.
  explicit Av2LogWriter(std::string log_dir);

  /// calibration/egovehicle_SE3_sensor.feather and intrinsics.feather.
  void write_calibration(const Calibration& calib) const;
  /// city_SE3_egovehicle.feather (ego → city per timestamp, ns).
  void write_poses(const std::vector<int64_t>& timestamps_ns,
                   const std::vector<Pose3>& ego2city) const;
  /// sensors/lidar/<t>.feather: x, y, z float16, intensity uint8,
  /// laser_number uint8 (0), offset_ns int32 (0), LZ4 compressed.
  void write_sweep(int64_t timestamp_ns, const LidarSweep& sweep) const;
  /// sensors/cameras/<camera>/<t>.jpg from 8-bit BGR pixels (HWC).
  void write_image(const std::string& camera, int64_t timestamp_ns, const std::vector<uint8_t>& bgr,
                   int width, int height) const;
  /// map/log_map_archive_<log>____<city>_city_0.json.
  void write_map(const std::string& json_text, const std::string& city) const;

  const std::string& dir() const { return dir_; }

 private:
  std::string dir_, id_;
};

}  // namespace dtcl::synth
