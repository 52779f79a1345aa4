// One Argoverse 2 sensor-dataset log read natively from its directory
// (shared/spec/data.md §4.1–4.5): calibration, ego poses, the lidar sweeps
// and the 7 ring cameras synchronised to each sweep, and the map file.
//
//   Av2Log log("/data/av2/sensor/val/7fab2350-...", opt);
//   for (const Av2Frame& f : log.frames()) {
//     FrameInfo info = log.frame_info(f, index);  // poses, K, ego→img per camera
//   }
//
// Frames: the model frame is the ego frame (x forward, y left, z up); the
// lidar frame is the ego frame (sweeps are motion-compensated into it).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/geometry/pose.h"
#include "data/sample.h"

namespace dtcl::data::av2 {

/// The 7 ring cameras in MapTR's order (front_center, front_right,
/// front_left, rear_right, rear_left, side_right, side_left).
const std::vector<std::string>& ring_cameras();
/// The 6 logs MapTR excludes (4 official map-change logs + 2 failures).
const std::vector<std::string>& excluded_logs();
bool is_excluded_log(const std::string& log_id);

/// Intrinsics of one camera (intrinsics.feather).
struct CameraIntrinsics {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< pixels
  int width = 0, height = 0;                        ///< pixels
};

/// calibration/egovehicle_SE3_sensor.feather + intrinsics.feather.
struct Calibration {
  std::map<std::string, Pose3> sensor2ego;             ///< every sensor row
  std::map<std::string, CameraIntrinsics> intrinsics;  ///< every camera row
};

/// Reads `<log_dir>/calibration/*.feather`. Throws dtcl::Error naming the
/// file for a missing file or column.
Calibration read_calibration(const std::string& log_dir);

/// city_SE3_egovehicle.feather: ego → city pose per timestamp (ns).
class PoseTable {
 public:
  PoseTable() = default;
  explicit PoseTable(const std::string& path);
  /// The pose at exactly `timestamp_ns`; throws
  /// "no ego pose at timestamp <t>" naming the file when absent.
  const Pose3& at(int64_t timestamp_ns) const;
  bool has(int64_t timestamp_ns) const { return poses_.count(timestamp_ns) != 0; }
  size_t size() const { return poses_.size(); }

 private:
  std::string path_;
  std::map<int64_t, Pose3> poses_;
};

/// Integer file stems of `dir/*<ext>`, sorted ascending (other files are
/// ignored; a missing directory gives none).
std::vector<int64_t> list_timestamps(const std::string& dir, const std::string& ext);

/// The element of `sorted` closest to `t` if |Δ| <= tolerance_ns, else -1
/// (ties go to the earlier timestamp).
int64_t closest_within(const std::vector<int64_t>& sorted, int64_t t, int64_t tolerance_ns);

/// A lidar sweep and the image timestamp of each ring camera matched to it.
struct Av2Frame {
  int64_t lidar_ns = 0;
  std::vector<int64_t> camera_ns;  ///< one per Av2LogOptions::cameras
};

struct Av2LogOptions {
  std::vector<std::string> cameras = ring_cameras();
  /// Largest |lidar − image| time accepted for a camera match.
  int64_t sync_tolerance_ns = 16'670'000;
};

/// A LiDAR sweep in the ego frame (float16 xyz widened to float).
struct LidarSweep {
  std::vector<float> xyz;          ///< [N * 3], metres
  std::vector<uint8_t> intensity;  ///< [N]
};

/// Reads `sensors/lidar/<ts>.feather` (columns x, y, z, intensity).
LidarSweep read_sweep(const std::string& path);

class Av2Log {
 public:
  /// Reads calibration and poses and indexes the sensor files of `log_dir`
  /// (its name is the log id). Lidar sweeps with a camera missing within the
  /// tolerance are dropped (MapTR discards such samples) and counted.
  Av2Log(const std::string& log_dir, Av2LogOptions opt = {});

  const std::string& id() const { return id_; }
  const std::string& dir() const { return dir_; }
  /// `map/log_map_archive_*.json`; throws if there is not exactly one.
  const std::string& map_path() const { return map_path_; }
  /// City code from the map file name (e.g. "PIT"), "" if absent.
  const std::string& city() const { return city_; }
  const Calibration& calibration() const { return calib_; }
  const PoseTable& poses() const { return poses_; }
  /// Synchronised frames in timestamp order.
  const std::vector<Av2Frame>& frames() const { return frames_; }
  /// Lidar sweeps dropped for lack of a camera image.
  int num_dropped() const { return dropped_; }

  std::string lidar_path(int64_t lidar_ns) const;
  std::string image_path(const std::string& camera, int64_t image_ns) const;

  /// Sample metadata of `frame` (index `frame_index` inside the log): ego
  /// pose at the lidar time, per camera K, cam→ego, its own ego pose (at the
  /// image time), cam→model (= ego of the lidar time) and model→img
  /// (K4 · model2cam, original resolution).
  FrameInfo frame_info(const Av2Frame& frame, int frame_index) const;

 private:
  std::string dir_, id_, map_path_, city_;
  Av2LogOptions opt_;
  Calibration calib_;
  PoseTable poses_;
  std::vector<Av2Frame> frames_;
  int dropped_ = 0;
};

}  // namespace dtcl::data::av2
