// Native reader of the nuScenes tables (v1.0-trainval / v1.0-mini /
// v1.0-test, and the Lyft L5 variant of the schema) with the indexes of
// data.md §1.3. Parsed with simdjson; references are resolved to row
// indices at load time so a sample costs no string look-ups.
//
//   auto db = dtcl::data::nusc::NuScenesDb::load("/data/nuscenes", "v1.0-mini");
//   for (const auto& sc : db.scenes()) {
//     for (uint32_t s : db.scene_samples(sc)) {          // first → next chain
//       uint32_t cam = db.sample_data_of(s, "CAM_FRONT");  // kNone if absent
//     }
//   }
//
// Tables read: scene, sample, sample_data, calibrated_sensor, ego_pose,
// sensor, log (map.json is optional). Tolerated quirks: float timestamps,
// missing width/height, dangling prev/next links, tokens of any length.
// sample_data prev/next (the sweep chains) are not kept.
//
// Speed (v1.0-trainval: 2.6 M sample_data + 2.6 M ego_pose rows): the two
// big tables are parsed on two threads; sample_data tokens and file names
// live in one StringArena and every token index is a TokenIndex over
// string views, so a row costs no allocation (docs/data_nuscenes.md).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/geometry/pose.h"
#include "data/nuscenes/string_arena.h"
#include "data/nuscenes/token_index.h"

namespace dtcl::data::nusc {

struct SensorRow {
  std::string token, channel, modality;
};
struct CalibratedSensorRow {
  std::string token;
  uint32_t sensor = kNone;
  Pose3 sensor2ego;
  bool has_intrinsic = false;
  std::array<double, 9> intrinsic{};  ///< row-major K
};
struct EgoPoseRow {
  Pose3 ego2global;
  int64_t timestamp = 0;
};
struct LogRow {
  std::string token, logfile, vehicle, date_captured, location;
};
struct SceneRow {
  std::string token, name, description;
  uint32_t log = kNone;
  int nbr_samples = 0;
  uint32_t first_sample = kNone, last_sample = kNone;
};
struct SampleRow {
  std::string token;
  int64_t timestamp = 0;
  uint32_t scene = kNone;
  uint32_t prev = kNone, next = kNone;  ///< kNone for "" or a dangling token
  /// Key-frame sample_data of this sample, one per channel (sensor row
  /// index → sample_data row), built from is_key_frame rows only.
  std::vector<std::pair<uint32_t, uint32_t>> data;
};
/// `token` and `filename` view characters owned by the NuScenesDb.
struct SampleDataRow {
  std::string_view token;
  uint32_t sample = kNone, ego_pose = kNone, calibrated_sensor = kNone;
  std::string_view filename;
  int width = 0, height = 0;
  int64_t timestamp = 0;
  bool is_key_frame = false;
};

class NuScenesDb {
 public:
  /// Loads `<root>/<version>/*.json`. Throws dtcl::Error(kData, file, ...)
  /// for a missing table, a malformed row, a zero/NaN quaternion (naming
  /// the token) or a reference to an unknown token (naming both).
  static NuScenesDb load(const std::string& root, const std::string& version);

  const std::string& root() const { return root_; }
  const std::string& version() const { return version_; }

  const std::vector<SceneRow>& scenes() const { return scenes_; }
  const std::vector<SampleRow>& samples() const { return samples_; }
  const std::vector<SampleDataRow>& sample_data() const { return sample_data_; }
  const std::vector<CalibratedSensorRow>& calibrated_sensors() const { return calib_; }
  const std::vector<EgoPoseRow>& ego_poses() const { return ego_poses_; }
  const std::vector<SensorRow>& sensors() const { return sensors_; }
  const std::vector<LogRow>& logs() const { return logs_; }

  /// Row index of a token, or kNone. table: "scene", "sample",
  /// "sample_data", "calibrated_sensor", "ego_pose", "sensor", "log".
  uint32_t find(std::string_view table, std::string_view token) const;
  /// Row index of a token; throws dtcl::Error(kData, token, "unknown <table> token").
  uint32_t at(std::string_view table, std::string_view token) const;

  /// The key-frame sample_data row of `sample` for `channel`, or kNone.
  uint32_t sample_data_of(uint32_t sample, const std::string& channel) const;
  /// `<root>/<filename>` of a sample_data row.
  std::string path_of(uint32_t sample_data) const;
  /// Channel of a sample_data row (through calibrated_sensor → sensor).
  const std::string& channel_of(uint32_t sample_data) const;
  /// The scene's samples from first_sample_token along `next` (stops at ""
  /// or a dangling token, or after a cycle would start).
  std::vector<uint32_t> scene_samples(const SceneRow& scene) const;
  /// Scene row by name, or kNone.
  uint32_t scene_by_name(const std::string& name) const;
  /// Location (map name) of a scene, through its log.
  const std::string& location_of(const SceneRow& scene) const;

 private:
  std::string root_, version_;
  std::vector<SceneRow> scenes_;
  std::vector<SampleRow> samples_;
  std::vector<SampleDataRow> sample_data_;
  std::vector<CalibratedSensorRow> calib_;
  std::vector<EgoPoseRow> ego_poses_;
  std::vector<SensorRow> sensors_;
  std::vector<LogRow> logs_;
  StringArena strings_;     ///< sample_data tokens and file names
  StringArena ego_tokens_;  ///< ego_pose tokens (filled by the other parse thread)
  /// One per table, in the order of kTableNames (nuscenes_db.cpp); the
  /// sample_data one is built on the first sample_data look-up (nothing
  /// in loading needs it, and it is the biggest).
  mutable std::array<TokenIndex, 7> index_;
  std::unique_ptr<std::once_flag> sample_data_indexed_ = std::make_unique<std::once_flag>();
  std::unordered_map<std::string, uint32_t> scene_names_;
  friend struct DbLoader;
};

}  // namespace dtcl::data::nusc
