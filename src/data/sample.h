// Sample metadata: what a dataset reader produces for one key frame, before
// any image is decoded. Shared by the nuScenes reader, the Argoverse 2
// reader and the synthetic world; turned into tensors by the pipeline
// (data/batch.h).
//
// Frames (see core/geometry/pose.h): the *model frame* is the frame the map
// is predicted in — nuScenes: the key frame's LIDAR_TOP (x right, y forward);
// Argoverse 2: the ego frame (x forward, y left). Transforms are named a2b.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "core/geometry/pose.h"
#include "data/can_bus.h"

namespace dtcl::data {

struct CameraInfo {
  std::string name;                                          ///< e.g. CAM_FRONT, ring_front_center
  std::string image_path;                                    ///< absolute path of the image file
  int width = 0;                                             ///< original image width (pixels)
  int height = 0;                                            ///< original image height (pixels)
  Eigen::Matrix3d intrinsics = Eigen::Matrix3d::Identity();  ///< K, original resolution
  Pose3 cam2ego;     ///< camera → ego at the camera timestamp
  Pose3 ego2global;  ///< ego pose at the camera timestamp
  /// camera → model frame of the key frame (through each camera's own ego
  /// pose: model2ego⁻¹ · ego2global_key⁻¹ · ego2global_cam · cam2ego).
  Pose3 cam2model;
  /// 4×4 projection model frame → image pixels (padded K · model2cam),
  /// original resolution, before any resize (the pipeline rescales it).
  Eigen::Matrix4d model2img = Eigen::Matrix4d::Identity();
};

/// The file format of a key frame's LiDAR sweep, set by the dataset reader
/// that found the file (data/lidar_sweep.h reads either).
enum class LidarFormat {
  kNone,        ///< no sweep (raw camera-only inputs)
  kNuscPcdBin,  ///< nuScenes `.pcd.bin`: float32 x y z intensity ring, LIDAR_TOP frame
  kAv2Feather,  ///< Argoverse 2 sweep `.feather`: float16 x y z (+ intensity), ego frame
};

/// One key frame.
struct FrameInfo {
  std::string token;         ///< sample token (nuScenes) / "<log>_<timestamp>" (AV2)
  std::string scene;         ///< scene name (nuScenes) or log id (AV2)
  int frame_index = 0;       ///< index of the key frame inside its scene
  int64_t timestamp_us = 0;  ///< microseconds
  std::string location;      ///< map name (nuScenes location / AV2 city + log)
  Pose3 model2ego;           ///< nuScenes: lidar2ego; AV2: identity
  Pose3 ego2global;          ///< ego pose at the key frame (lidar) timestamp
  std::string lidar_path;    ///< LiDAR sweep of the key frame ("" if none)
  LidarFormat lidar_format = LidarFormat::kNone;  ///< the format of lidar_path
  std::vector<CameraInfo> cameras;                ///< in the configured camera order
  /// MapTR's absolute can_bus of this frame (data/can_bus.h) when its CAN
  /// signals are known: from the nuScenes CAN-bus expansion (data.can_bus),
  /// or verbatim from a calibration file's "can_bus". Unset: the loader
  /// builds it from ego2global with zeros at [7:16].
  std::optional<CanBusVector> can_bus;
};

/// A training / evaluation sample: the current key frame, its history and
/// its vector ground truth.
struct Sample {
  FrameInfo current;
  /// history[k] is the key frame k+1 steps before `current` in the same
  /// scene; at a scene start the current frame is repeated (zero motion).
  std::vector<FrameInfo> history;
  /// history[k]'s model frame → current model frame (SE(3)) and its SE(2)
  /// part (yaw + x/y translation), used to warp history predictions.
  std::vector<Pose3> history2current;
  std::vector<Pose2> history2current_se2;
  /// Ground truth in the current model frame: raw clipped vertices per
  /// instance (MapTR `_format_gt`), labels index the configured classes.
  std::vector<MapInstance> gt;
  /// Ground truth of each history frame in that frame's own model frame.
  std::vector<std::vector<MapInstance>> history_gt;
};

}  // namespace dtcl::data
