// libFuzzer target for the nuScenes table reader (NuScenesDb::load) and the
// token graph it resolves.
//
// Input: NUL-separated parts (fuzz_input.h), one per table in load order:
// sensor, calibrated_sensor, ego_pose, log, scene, sample, sample_data. Every input must load or
// raise dtcl::Error; a loaded database must answer every query of the public API without reading
// out of bounds.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "data/nuscenes/nuscenes_db.h"
#include "fuzz_input.h"

namespace {

constexpr std::array<const char*, 7> kTables = {
    "sensor", "calibrated_sensor", "ego_pose", "log", "scene", "sample", "sample_data"};

void walk(const dtcl::data::nusc::NuScenesDb& db) {
  using dtcl::data::nusc::kNone;
  size_t touched = 0;
  for (const auto& scene : db.scenes()) {
    touched += db.location_of(scene).size();
    touched += db.scene_by_name(scene.name) != kNone;
    for (const uint32_t s : db.scene_samples(scene)) {
      for (const auto& sensor : db.sensors()) {
        const uint32_t sd = db.sample_data_of(s, sensor.channel);
        if (sd == kNone) continue;
        touched += db.path_of(sd).size() + db.channel_of(sd).size();
        touched += db.find("sample_data", db.sample_data()[sd].token) == sd;
      }
    }
  }
  for (uint32_t sd = 0; sd < db.sample_data().size(); ++sd) {
    const auto& row = db.sample_data()[sd];
    if (row.ego_pose != kNone) touched += db.ego_poses().at(row.ego_pose).timestamp != 0;
    touched += db.channel_of(sd).size();
  }
  if (touched == static_cast<size_t>(-1)) __builtin_trap();  // keeps the reads
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const dtcl::fuzz::TempDir dir;
  const auto parts = dtcl::fuzz::split_parts(data, size);
  for (size_t i = 0; i < kTables.size(); ++i) {
    dir.write(std::string("v1.0-fuzz/") + kTables[i] + ".json",
              i < parts.size() ? parts[i] : std::string_view());
  }
  try {
    walk(dtcl::data::nusc::NuScenesDb::load(dir.path(), "v1.0-fuzz"));
  } catch (const dtcl::Error&) {
  }
  return 0;
}
