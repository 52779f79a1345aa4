// The nuScenes CAN-bus expansion's `pose` messages and the can_bus[7:16]
// signals MapTR's info converter takes from them
// (tools/data_converter/nuscenes_converter.py `_get_can_bus_info`).
//
//   auto msgs = read_can_pose_messages(can_pose_path(dir, "scene-0061"));
//   CanSignals s = maptr_can_signals(msgs, sample_timestamp_us);
//
// File: `<can_bus dir>/<scene name>_pose.json`, a JSON array of objects
// {"utime": int µs, "pos": [3], "orientation": [4], "accel": [3],
//  "rotation_rate": [3], "vel": [3]} (no other keys: MapTR appends every key
// but utime / pos / orientation to can_bus, so another key would break its
// 18-value layout).
//
// MapTR's choice, reproduced exactly: scanning the messages in file order,
// the *chosen* message is the last one before the first message with utime >
// the sample timestamp (the first message if that is already later). pos /
// orientation would come from the chosen message but MapTR's dataset
// overwrites them with the ego pose; the 9 signals are the chosen message's
// remaining keys in the order that message lists them (the expansion's
// files list accel, rotation_rate, vel), but their values are read from the
// message that ended the scan (`pose[key]` with the loop variable): the
// first message with utime > timestamp, or the last message when none is
// later. Scenes the devkit blacklists (no CAN data), scene names the devkit
// refuses (not `scene-NNNN`) and scenes without a file get zeros, as MapTR's
// `except: return np.zeros(18)` does. A file that exists but is malformed
// or empty is an error here (MapTR would silently zero a malformed one and
// crash on an empty one).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "data/can_bus.h"

namespace dtcl::data::nusc {

/// One `pose` message.
struct CanPoseMessage {
  int64_t utime = 0;  ///< microseconds (same clock as sample timestamps)
  /// accel, rotation_rate, vel (m/s², rad/s, m/s), by name in that order.
  std::array<std::array<double, 3>, 3> signal{};
  /// The message's own key order: order[k] indexes `signal` for the k-th
  /// of the three keys as listed in the file.
  std::array<int, 3> order{0, 1, 2};
};

/// `<can_bus_dir>/<scene>_pose.json`.
std::string can_pose_path(const std::string& can_bus_dir, const std::string& scene);

/// The messages of a pose file. Throws dtcl::Error(kIo, path) when it cannot
/// be read and dtcl::Error(kData, path, "message <i>, key \"<k>\": expected
/// ..., got ...") on a bad message; an empty array is an error.
std::vector<CanPoseMessage> read_can_pose_messages(const std::string& path);
/// The same from text; `where` names the source in errors.
std::vector<CanPoseMessage> parse_can_pose_messages(std::string_view text,
                                                    const std::string& where);

/// can_bus[7:16] for a sample at `timestamp_us` as MapTR builds it (see the
/// banner). `msgs` must not be empty.
CanSignals maptr_can_signals(const std::vector<CanPoseMessage>& msgs, int64_t timestamp_us);

/// True when MapTR gets no CAN data for `scene` whatever the files: the
/// devkit's can_blacklist (scenes 161–168, 170–176, 309–314) and names
/// that are not `scene-` + 4 digits (the devkit asserts the form).
bool can_bus_unavailable(const std::string& scene);

}  // namespace dtcl::data::nusc
