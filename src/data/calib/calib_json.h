// The calibration JSON of one camera frame: what `dtcl infer --image ...
// --calib FILE` needs besides the pixels to run a model on raw inputs, and
// what `dtcl infer --sample TOKEN --write-calib FILE` writes for a dataset
// sample (docs/demo.md describes the format with an example).
//
//   {"format": "dtcl-calib-1",
//    "token": "my_frame",                                   // optional
//    "ego2global": {"rotation": [w, x, y, z], "translation": [x, y, z]},
//    "lidar2ego":  {"rotation": [...], "translation": [...]},  // see below
//    "cameras": [
//      {"name": "CAM_FRONT", "width": 1600, "height": 900,
//       "intrinsics": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],
//       "sensor2ego": {"rotation": [...], "translation": [...]},
//       "ego2global": {...},                  // optional: the camera's own ego pose
//       "lidar2img": [[...], [...], [...], [...]]},            // optional
//      ...],
//    "can_bus": [18 numbers]}                                // optional
//
// "lidar" is the model frame (nuScenes: LIDAR_TOP; Argoverse 2: the ego
// frame, lidar2ego = identity). Poses follow nuScenes' calibrated_sensor /
// ego_pose convention: a2b maps a point in a into b, rotation is a unit
// (w, x, y, z) quaternion. Each camera gives its extrinsics either as
// "sensor2ego" (then the frame's "lidar2ego" is required and the camera's
// "ego2global" defaults to the frame's) or directly as "sensor2lidar"
// (camera → model frame), not both. From them, exactly as the dataset
// readers do:
//   sensor2lidar = (ego2global · lidar2ego)⁻¹ · cam ego2global · sensor2ego
//   lidar2img    = [K 0; 0 1] · sensor2lidar⁻¹   (original resolution)
// A given "lidar2img" replaces the computed projection. The image pipeline
// then resizes / pads the images and scales lidar2img with them.
//
// "can_bus" is MapTR's img_metas can_bus of the frame in the absolute form its
// dataset builds (data/can_bus.h): translation, quaternion (w, x, y, z), the
// 9 CAN signals, patch angle in rad and deg. The frame then carries it
// (FrameInfo::can_bus): the network gets [3:17] verbatim, and [0:3] / [17]
// become the deltas to the previous frame, which a calibration frame does
// not have, so they are 0 whatever the file says: MapTR's forward_test
// rule for a scene's first frame. Without the key, can_bus is built from
// "ego2global" with zeros at [7:16]. calib_json writes it when the frame
// carries one (a nuScenes frame read with the CAN-bus expansion).
//
// Errors name the file and the key (e.g. "cameras[2].intrinsics") and the
// expected form: dtcl::Error(kData, path, ...).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "data/sample.h"

namespace dtcl::data {

/// The frame described by the calibration JSON at `path`, its cameras in
/// the order of `camera_names` (the config's data.cameras; the file must
/// list exactly these, in this order) reading `image_paths` (one per
/// camera). The token is the file's "token", else the file's stem.
FrameInfo read_calib_json(const std::string& path, const std::vector<std::string>& image_paths,
                          const std::vector<std::string>& camera_names);

/// The same, from parsed JSON; `where` names the source in errors.
FrameInfo frame_from_calib_json(const nlohmann::json& j, const std::string& where,
                                const std::vector<std::string>& image_paths,
                                const std::vector<std::string>& camera_names);

/// The calibration JSON of a dataset frame (poses form: lidar2ego,
/// ego2global, per camera sensor2ego and its own ego2global), which
/// read_calib_json turns back into the same matrices.
nlohmann::json calib_json(const FrameInfo& frame);

/// Writes calib_json(frame) to `path` atomically.
void write_calib_json(const std::string& path, const FrameInfo& frame);

/// A sample of one frame with no past: each of the `history_frames`
/// history frames is the frame itself with zero motion (what the dataset
/// readers give at a scene start) and there is no GT.
Sample single_frame_sample(const FrameInfo& frame, int history_frames);

}  // namespace dtcl::data
