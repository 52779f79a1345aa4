#include "data/nuscenes/nuscenes_db.h"

#include <simdjson.h>

#include <filesystem>
#include <functional>
#include <string_view>
#include <unordered_set>

#include "core/error.h"
#include "data/map/json_fields.h"

namespace dtcl::data::nusc {

using simdjson::ondemand::value;
namespace json = dtcl::data::json;

// Parses one table file: a JSON array of flat objects; `on_field` sees every
// (key, value) of row `i`, `on_row_end` closes the row.
struct DbLoader {
  static void table(const std::string& path, const std::function<void(size_t)>& on_row_begin,
                    const std::function<void(std::string_view, value)>& on_field,
                    const std::function<void()>& on_row_end) {
    simdjson::padded_string text;
    if (simdjson::padded_string::load(path).get(text))
      DTCL_FAIL(ErrorKind::kData, path, "table not found");
    simdjson::ondemand::parser parser;
    simdjson::ondemand::document doc = json::take(parser.iterate(text), path, "document");
    simdjson::ondemand::array rows = json::take(doc.get_array(), path, "expected an array of rows");
    size_t i = 0;
    for (auto row : rows) {
      simdjson::ondemand::object obj = json::take(row.get_object(), path, "row");
      on_row_begin(i);
      for (auto field : obj) {
        std::string_view key = json::take(field.unescaped_key(), path, "key");
        on_field(key, json::take(field.value(), path, key));
      }
      on_row_end();
      ++i;
    }
  }

  static Pose3 pose(const std::vector<double>& q, const std::vector<double>& t,
                    const std::string& path, const std::string& token) {
    DTCL_CHECK(q.size() == 4, ErrorKind::kData, path, "row ", token, ": rotation needs 4 values, got ",
               q.size());
    DTCL_CHECK(t.size() == 3, ErrorKind::kData, path, "row ", token,
               ": translation needs 3 values, got ", t.size());
    return Pose3::from_wxyz({q[0], q[1], q[2], q[3]}, {t[0], t[1], t[2]}, path + " row " + token);
  }
};

namespace {

uint32_t resolve(const std::unordered_map<std::string, uint32_t>& idx, const std::string& tok) {
  if (tok.empty()) return kNone;
  auto it = idx.find(tok);
  return it == idx.end() ? kNone : it->second;
}

uint32_t require_ref(const std::unordered_map<std::string, uint32_t>& idx, const std::string& tok,
                     const std::string& path, const char* table, const std::string& row) {
  auto it = idx.find(tok);
  DTCL_CHECK(it != idx.end(), ErrorKind::kData, path, "row ", row, " refers to unknown ", table,
             " token '", tok, "'");
  return it->second;
}

}  // namespace

NuScenesDb NuScenesDb::load(const std::string& root, const std::string& version) {
  NuScenesDb db;
  db.root_ = root;
  db.version_ = version;
  const std::string dir = root + "/" + version;
  DTCL_CHECK(std::filesystem::is_directory(dir), ErrorKind::kData, dir,
             "table directory not found");
  auto& ix = db.index_;
  std::vector<double> q, t;
  std::string token;

  // sensor
  {
    const std::string p = dir + "/sensor.json";
    SensorRow r;
    DbLoader::table(
        p, [&](size_t) { r = SensorRow(); },
        [&](std::string_view k, value v) {
          if (k == "token") r.token = json::str(v, p, k);
          else if (k == "channel") r.channel = json::str(v, p, k);
          else if (k == "modality") r.modality = json::str(v, p, k);
        },
        [&] {
          ix["sensor"][r.token] = static_cast<uint32_t>(db.sensors_.size());
          db.sensors_.push_back(r);
        });
  }
  // calibrated_sensor
  {
    const std::string p = dir + "/calibrated_sensor.json";
    CalibratedSensorRow r;
    std::string sensor;
    std::vector<double> k3;
    DbLoader::table(
        p, [&](size_t) { r = CalibratedSensorRow(); q.clear(); t.clear(); k3.clear(); sensor.clear(); },
        [&](std::string_view k, value v) {
          if (k == "token") r.token = json::str(v, p, k);
          else if (k == "sensor_token") sensor = json::str(v, p, k);
          else if (k == "rotation") json::numbers(v, q, p, k);
          else if (k == "translation") json::numbers(v, t, p, k);
          else if (k == "camera_intrinsic") json::numbers(v, k3, p, k);
        },
        [&] {
          r.sensor = require_ref(ix["sensor"], sensor, p, "sensor", r.token);
          r.sensor2ego = DbLoader::pose(q, t, p, r.token);
          DTCL_CHECK(k3.empty() || k3.size() == 9, ErrorKind::kData, p, "row ", r.token,
                     ": camera_intrinsic needs 3x3 values, got ", k3.size());
          if (k3.size() == 9) {
            r.has_intrinsic = true;
            std::copy(k3.begin(), k3.end(), r.intrinsic.begin());
          }
          ix["calibrated_sensor"][r.token] = static_cast<uint32_t>(db.calib_.size());
          db.calib_.push_back(r);
        });
  }
  // ego_pose (millions of rows in trainval: no per-row allocations beyond the token map)
  {
    const std::string p = dir + "/ego_pose.json";
    EgoPoseRow r;
    auto& idx = ix["ego_pose"];
    DbLoader::table(
        p, [&](size_t) { r = EgoPoseRow(); q.clear(); t.clear(); token.clear(); },
        [&](std::string_view k, value v) {
          if (k == "token") token = json::str(v, p, k);
          else if (k == "rotation") json::numbers(v, q, p, k);
          else if (k == "translation") json::numbers(v, t, p, k);
          else if (k == "timestamp") r.timestamp = json::integer(v, p, k);
        },
        [&] {
          r.ego2global = DbLoader::pose(q, t, p, token);
          idx.emplace(token, static_cast<uint32_t>(db.ego_poses_.size()));
          db.ego_poses_.push_back(r);
        });
  }
  // log
  {
    const std::string p = dir + "/log.json";
    LogRow r;
    DbLoader::table(
        p, [&](size_t) { r = LogRow(); },
        [&](std::string_view k, value v) {
          if (k == "token") r.token = json::str(v, p, k);
          else if (k == "logfile") r.logfile = json::str(v, p, k);
          else if (k == "vehicle") r.vehicle = json::str(v, p, k);
          else if (k == "date_captured") r.date_captured = json::str(v, p, k);
          else if (k == "location") r.location = json::str(v, p, k);
        },
        [&] {
          ix["log"][r.token] = static_cast<uint32_t>(db.logs_.size());
          db.logs_.push_back(r);
        });
  }
  // scene (sample links resolved after the sample table)
  std::vector<std::pair<std::string, std::string>> scene_ends;
  {
    const std::string p = dir + "/scene.json";
    SceneRow r;
    std::string log, first, last;
    DbLoader::table(
        p, [&](size_t) { r = SceneRow(); log.clear(); first.clear(); last.clear(); },
        [&](std::string_view k, value v) {
          if (k == "token") r.token = json::str(v, p, k);
          else if (k == "name") r.name = json::str(v, p, k);
          else if (k == "description") r.description = json::str(v, p, k);
          else if (k == "log_token") log = json::str(v, p, k);
          else if (k == "nbr_samples") r.nbr_samples = static_cast<int>(json::integer(v, p, k));
          else if (k == "first_sample_token") first = json::str(v, p, k);
          else if (k == "last_sample_token") last = json::str(v, p, k);
        },
        [&] {
          r.log = require_ref(ix["log"], log, p, "log", r.token);
          ix["scene"][r.token] = static_cast<uint32_t>(db.scenes_.size());
          db.scene_names_[r.name] = static_cast<uint32_t>(db.scenes_.size());
          db.scenes_.push_back(r);
          scene_ends.emplace_back(first, last);
        });
  }
  // sample
  std::vector<std::pair<std::string, std::string>> links;
  {
    const std::string p = dir + "/sample.json";
    SampleRow r;
    std::string scene, prev, next;
    DbLoader::table(
        p, [&](size_t) { r = SampleRow(); scene.clear(); prev.clear(); next.clear(); },
        [&](std::string_view k, value v) {
          if (k == "token") r.token = json::str(v, p, k);
          else if (k == "timestamp") r.timestamp = json::integer(v, p, k);
          else if (k == "scene_token") scene = json::str(v, p, k);
          else if (k == "prev") prev = json::str(v, p, k);
          else if (k == "next") next = json::str(v, p, k);
        },
        [&] {
          r.scene = require_ref(ix["scene"], scene, p, "scene", r.token);
          ix["sample"][r.token] = static_cast<uint32_t>(db.samples_.size());
          db.samples_.push_back(r);
          links.emplace_back(prev, next);
        });
    const auto& sidx = ix["sample"];
    for (size_t i = 0; i < db.samples_.size(); ++i) {
      // Dangling links (the Lyft excerpt) are treated as chain ends.
      db.samples_[i].prev = resolve(sidx, links[i].first);
      db.samples_[i].next = resolve(sidx, links[i].second);
    }
    for (size_t i = 0; i < db.scenes_.size(); ++i) {
      db.scenes_[i].first_sample = resolve(sidx, scene_ends[i].first);
      db.scenes_[i].last_sample = resolve(sidx, scene_ends[i].second);
    }
  }
  // sample_data
  {
    const std::string p = dir + "/sample_data.json";
    SampleDataRow r;
    std::string sample, ego, calib;
    auto& idx = ix["sample_data"];
    const auto& sidx = ix["sample"];
    const auto& eidx = ix["ego_pose"];
    const auto& cidx = ix["calibrated_sensor"];
    DbLoader::table(
        p, [&](size_t) { r = SampleDataRow(); },
        [&](std::string_view k, value v) {
          if (k == "token") r.token = json::str(v, p, k);
          else if (k == "sample_token") sample = json::str(v, p, k);
          else if (k == "ego_pose_token") ego = json::str(v, p, k);
          else if (k == "calibrated_sensor_token") calib = json::str(v, p, k);
          else if (k == "filename") r.filename = json::str(v, p, k);
          else if (k == "width") r.width = json::is_null(v) ? 0 : static_cast<int>(json::integer(v, p, k));
          else if (k == "height") r.height = json::is_null(v) ? 0 : static_cast<int>(json::integer(v, p, k));
          else if (k == "timestamp") r.timestamp = json::integer(v, p, k);
          else if (k == "is_key_frame") r.is_key_frame = json::boolean(v, p, k);
        },
        [&] {
          r.sample = require_ref(sidx, sample, p, "sample", r.token);
          r.ego_pose = require_ref(eidx, ego, p, "ego_pose", r.token);
          r.calibrated_sensor = require_ref(cidx, calib, p, "calibrated_sensor", r.token);
          const uint32_t row = static_cast<uint32_t>(db.sample_data_.size());
          idx.emplace(r.token, row);
          if (r.is_key_frame)
            db.samples_[r.sample].data.emplace_back(db.calib_[r.calibrated_sensor].sensor, row);
          db.sample_data_.push_back(std::move(r));
        });
  }
  return db;
}

uint32_t NuScenesDb::find(const std::string& table, const std::string& token) const {
  auto t = index_.find(table);
  if (t == index_.end()) return kNone;
  auto it = t->second.find(token);
  return it == t->second.end() ? kNone : it->second;
}

uint32_t NuScenesDb::at(const std::string& table, const std::string& token) const {
  const uint32_t i = find(table, token);
  DTCL_CHECK(i != kNone, ErrorKind::kData, token, "unknown ", table, " token");
  return i;
}

uint32_t NuScenesDb::sample_data_of(uint32_t sample, const std::string& channel) const {
  for (const auto& [sensor, sd] : samples_.at(sample).data)
    if (sensors_[sensor].channel == channel) return sd;
  return kNone;
}

const std::string& NuScenesDb::channel_of(uint32_t sd) const {
  return sensors_[calib_[sample_data_.at(sd).calibrated_sensor].sensor].channel;
}

std::vector<uint32_t> NuScenesDb::scene_samples(const SceneRow& scene) const {
  std::vector<uint32_t> out;
  const uint32_t scene_row = find("scene", scene.token);
  if (scene.first_sample != kNone) {
    std::unordered_set<uint32_t> seen;
    for (uint32_t s = scene.first_sample; s != kNone && seen.insert(s).second; s = samples_[s].next) {
      if (samples_[s].scene != scene_row) break;
      out.push_back(s);
    }
    return out;
  }
  // First sample absent (an excerpt): the scene's samples in time order.
  for (uint32_t s = 0; s < samples_.size(); ++s)
    if (samples_[s].scene == scene_row) out.push_back(s);
  std::stable_sort(out.begin(), out.end(), [&](uint32_t a, uint32_t b) {
    return samples_[a].timestamp < samples_[b].timestamp;
  });
  return out;
}

uint32_t NuScenesDb::scene_by_name(const std::string& name) const {
  auto it = scene_names_.find(name);
  return it == scene_names_.end() ? kNone : it->second;
}

const std::string& NuScenesDb::location_of(const SceneRow& scene) const {
  return logs_.at(scene.log).location;
}

}  // namespace dtcl::data::nusc
