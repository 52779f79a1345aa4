#include "data/nuscenes/nuscenes_db.h"

#include <simdjson.h>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <future>
#include <string_view>
#include <unordered_set>

#include "core/error.h"
#include "data/map/json_fields.h"
#include "data/nuscenes/json_rows.h"

namespace dtcl::data::nusc {

using simdjson::ondemand::value;
namespace json = dtcl::data::json;

namespace {

// Tables in load (and error-priority) order; index_ is laid out the same way.
enum Table : size_t { kSensor, kCalib, kEgo, kLog, kScene, kSample, kSampleData, kNumTables };
constexpr std::array<std::string_view, kNumTables> kTableNames = {
    "sensor", "calibrated_sensor", "ego_pose", "log", "scene", "sample", "sample_data"};

size_t table_id(std::string_view name) {
  for (size_t i = 0; i < kNumTables; ++i)
    if (kTableNames[i] == name) return i;
  return kNumTables;
}

simdjson::padded_string load_text(const std::string& path) {
  simdjson::padded_string text;
  if (simdjson::padded_string::load(path).get(text))
    DTCL_FAIL(ErrorKind::kData, path, "table not found");
  return text;
}

// Blocks of the streamed tables (ego_pose, sample_data).
constexpr size_t kBlockBytes = size_t{32} << 20;

// Rows of a big table streamed in blocks; when the file does not split
// into blocks, `reset()` discards what was read and the whole file is parsed.
template <class OnField, class OnRowEnd, class Reset>
void read_big_table(const std::string& path, OnField&& on_field, OnRowEnd&& on_row_end,
                    Reset&& reset) {
  if (for_each_row_streamed(path, kBlockBytes, on_field, on_row_end)) return;
  reset();
  const auto text = load_text(path);
  simdjson::ondemand::parser parser;
  for_each_row(parser, text, path, on_field, on_row_end);
}

// A string field without a copy: a view into the table text when it has no
// escapes (tokens, file names), otherwise `spill`'s unescaped copy; null → "".
std::string_view text_of(value v, StringArena& spill, const std::string& path,
                         std::string_view key) {
  std::string_view raw = v.raw_json_token();
  while (!raw.empty() &&
         (raw.back() == ' ' || raw.back() == '\n' || raw.back() == '\r' || raw.back() == '\t'))
    raw.remove_suffix(1);
  if (raw.size() >= 2 && raw.front() == '"' && raw.back() == '"' &&
      raw.find('\\') == std::string_view::npos)
    return raw.substr(1, raw.size() - 2);
  if (json::is_null(v)) return {};
  return spill.add(json::take(v.get_string(), path, key));
}

Pose3 pose(const std::vector<double>& q, const std::vector<double>& t, const std::string& path,
           std::string_view token) {
  DTCL_CHECK(q.size() == 4, ErrorKind::kData, path, "row ", token,
             ": rotation needs 4 values, got ", q.size());
  DTCL_CHECK(t.size() == 3, ErrorKind::kData, path, "row ", token,
             ": translation needs 3 values, got ", t.size());
  const std::array<double, 4> wxyz{q[0], q[1], q[2], q[3]};
  const std::array<double, 3> xyz{t[0], t[1], t[2]};
  try {
    return Pose3::from_wxyz(wxyz, xyz);
  } catch (const Error&) {  // only a failing row pays for the location text
    return Pose3::from_wxyz(wxyz, xyz, path + " row " + std::string(token));
  }
}

uint32_t resolve(const TokenIndex& idx, std::string_view tok) {
  return tok.empty() ? kNone : idx.find(tok);
}

uint32_t require_ref(const TokenIndex& idx, std::string_view tok, const std::string& path,
                     const char* table, std::string_view row) {
  const uint32_t r = idx.find(tok);
  DTCL_CHECK(r != kNone, ErrorKind::kData, path, "row ", row, " refers to unknown ", table,
             " token '", tok, "'");
  return r;
}

uint32_t row_id(size_t n) { return static_cast<uint32_t>(n); }

// Rows to reserve for a table of `path` whose rows take at least about
// `row_bytes` bytes (0 for a missing file).
size_t rows_guess(const std::string& path, size_t row_bytes) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  return ec ? 0 : static_cast<size_t>(bytes) / row_bytes;
}

}  // namespace

// Table readers; a friend of NuScenesDb. The loader runs ego_pose on one
// thread and the other tables on another; sample_data keeps its ego_pose
// references as views (into its text) until both are done.
struct DbLoader {
  NuScenesDb& db;
  std::string dir;
  std::string_view last_token;  ///< the last sample_data row's token (in db.strings_)

  std::string path(Table t) const { return dir + "/" + std::string(kTableNames[t]) + ".json"; }

  void sensors(simdjson::ondemand::parser& parser) {
    const std::string p = path(kSensor);
    const auto text = load_text(p);
    SensorRow r;
    for_each_row(
        parser, text, p,
        [&](std::string_view k, value v) {
          if (k == "token")
            r.token = json::str(v, p, k);
          else if (k == "channel")
            r.channel = json::str(v, p, k);
          else if (k == "modality")
            r.modality = json::str(v, p, k);
        },
        [&] {
          db.sensors_.push_back(std::move(r));
          r = SensorRow();
        });
    index_tokens(db.sensors_, kSensor);
  }

  void calibrated_sensors(simdjson::ondemand::parser& parser) {
    const std::string p = path(kCalib);
    const auto text = load_text(p);
    CalibratedSensorRow r;
    std::string sensor;
    std::vector<double> q, t, k3;
    for_each_row(
        parser, text, p,
        [&](std::string_view k, value v) {
          if (k == "token")
            r.token = json::str(v, p, k);
          else if (k == "sensor_token")
            sensor = json::str(v, p, k);
          else if (k == "rotation")
            json::numbers(v, q, p, k);
          else if (k == "translation")
            json::numbers(v, t, p, k);
          else if (k == "camera_intrinsic")
            json::numbers(v, k3, p, k);
        },
        [&] {
          r.sensor = require_ref(db.index_[kSensor], sensor, p, "sensor", r.token);
          r.sensor2ego = pose(q, t, p, r.token);
          DTCL_CHECK(k3.empty() || k3.size() == 9, ErrorKind::kData, p, "row ", r.token,
                     ": camera_intrinsic needs 3x3 values, got ", k3.size());
          if (k3.size() == 9) {
            r.has_intrinsic = true;
            std::copy(k3.begin(), k3.end(), r.intrinsic.begin());
          }
          db.calib_.push_back(std::move(r));
          r = CalibratedSensorRow();
          q.clear();
          t.clear();
          k3.clear();
          sensor.clear();
        });
    index_tokens(db.calib_, kCalib);
  }

  // Millions of rows in trainval: streamed, no allocation per row (tokens
  // go to an arena).
  void ego_poses() {
    const std::string p = path(kEgo);
    auto& idx = db.index_[kEgo];
    const size_t guess = rows_guess(p, 200);  // ~230 bytes per trainval row
    db.ego_poses_.reserve(guess);
    idx.reserve(guess);
    EgoPoseRow r;
    std::vector<double> q, t;
    std::string_view token;
    read_big_table(
        p,
        [&](std::string_view k, value v) {
          if (k == "token")
            token = text_of(v, db.ego_tokens_, p, k);
          else if (k == "rotation")
            json::numbers(v, q, p, k);
          else if (k == "translation")
            json::numbers(v, t, p, k);
          else if (k == "timestamp")
            r.timestamp = json::integer(v, p, k);
        },
        [&] {
          r.ego2global = pose(q, t, p, token);
          idx.insert(db.ego_tokens_.add(token), row_id(db.ego_poses_.size()));
          db.ego_poses_.push_back(r);
          r = EgoPoseRow();
          q.clear();
          t.clear();
          token = {};
        },
        [&] {
          db.ego_poses_.clear();
          idx = TokenIndex();
          r = EgoPoseRow();
          q.clear();
          t.clear();
          token = {};  // may view the streamed block, freed by now
        });
  }

  void logs(simdjson::ondemand::parser& parser) {
    const std::string p = path(kLog);
    const auto text = load_text(p);
    LogRow r;
    for_each_row(
        parser, text, p,
        [&](std::string_view k, value v) {
          if (k == "token")
            r.token = json::str(v, p, k);
          else if (k == "logfile")
            r.logfile = json::str(v, p, k);
          else if (k == "vehicle")
            r.vehicle = json::str(v, p, k);
          else if (k == "date_captured")
            r.date_captured = json::str(v, p, k);
          else if (k == "location")
            r.location = json::str(v, p, k);
        },
        [&] {
          db.logs_.push_back(std::move(r));
          r = LogRow();
        });
    index_tokens(db.logs_, kLog);
  }

  // Scenes, then samples (whose links and the scenes' first/last samples
  // are resolved once all samples are indexed).
  void scenes_and_samples(simdjson::ondemand::parser& parser, size_t& stage) {
    stage = kScene;
    std::vector<std::pair<std::string, std::string>> scene_ends;
    {
      const std::string p = path(kScene);
      const auto text = load_text(p);
      SceneRow r;
      std::string log, first, last;
      for_each_row(
          parser, text, p,
          [&](std::string_view k, value v) {
            if (k == "token")
              r.token = json::str(v, p, k);
            else if (k == "name")
              r.name = json::str(v, p, k);
            else if (k == "description")
              r.description = json::str(v, p, k);
            else if (k == "log_token")
              log = json::str(v, p, k);
            else if (k == "nbr_samples")
              r.nbr_samples = static_cast<int>(json::integer(v, p, k));
            else if (k == "first_sample_token")
              first = json::str(v, p, k);
            else if (k == "last_sample_token")
              last = json::str(v, p, k);
          },
          [&] {
            r.log = require_ref(db.index_[kLog], log, p, "log", r.token);
            db.scene_names_[r.name] = row_id(db.scenes_.size());
            db.scenes_.push_back(std::move(r));
            scene_ends.emplace_back(std::move(first), std::move(last));
            r = SceneRow();
            log.clear();
            first.clear();
            last.clear();
          });
      index_tokens(db.scenes_, kScene);
    }
    stage = kSample;
    const std::string p = path(kSample);
    const auto text = load_text(p);
    std::vector<std::pair<std::string, std::string>> links;
    SampleRow r;
    std::string scene, prev, next;
    for_each_row(
        parser, text, p,
        [&](std::string_view k, value v) {
          if (k == "token")
            r.token = json::str(v, p, k);
          else if (k == "timestamp")
            r.timestamp = json::integer(v, p, k);
          else if (k == "scene_token")
            scene = json::str(v, p, k);
          else if (k == "prev")
            prev = json::str(v, p, k);
          else if (k == "next")
            next = json::str(v, p, k);
        },
        [&] {
          r.scene = require_ref(db.index_[kScene], scene, p, "scene", r.token);
          db.samples_.push_back(std::move(r));
          links.emplace_back(std::move(prev), std::move(next));
          r = SampleRow();
          scene.clear();
          prev.clear();
          next.clear();
        });
    index_tokens(db.samples_, kSample);
    const TokenIndex& sidx = db.index_[kSample];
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

  // sample_data, streamed: tokens and file names copied into db.strings_;
  // the ego_pose token of each row is left in `ego_refs` (copies in
  // `spill`), pushed after the row's sample reference and before its
  // calibrated_sensor reference are checked, so the caller can report
  // errors in row order.
  void sample_data(std::vector<std::string_view>& ego_refs, StringArena& spill) {
    const std::string p = path(kSampleData);
    const TokenIndex& sidx = db.index_[kSample];
    const TokenIndex& cidx = db.index_[kCalib];
    const size_t guess = rows_guess(p, 400);  // ~450 bytes per trainval row
    db.sample_data_.reserve(guess);
    ego_refs.reserve(guess);
    SampleDataRow r;
    std::string_view token, sample, ego, calib, filename;
    read_big_table(
        p,
        [&](std::string_view k, value v) {
          if (k == "token")
            token = text_of(v, spill, p, k);
          else if (k == "sample_token")
            sample = text_of(v, spill, p, k);
          else if (k == "ego_pose_token")
            ego = text_of(v, spill, p, k);
          else if (k == "calibrated_sensor_token")
            calib = text_of(v, spill, p, k);
          else if (k == "filename")
            filename = text_of(v, spill, p, k);
          else if (k == "width")
            r.width = json::is_null(v) ? 0 : static_cast<int>(json::integer(v, p, k));
          else if (k == "height")
            r.height = json::is_null(v) ? 0 : static_cast<int>(json::integer(v, p, k));
          else if (k == "timestamp")
            r.timestamp = json::integer(v, p, k);
          else if (k == "is_key_frame")
            r.is_key_frame = json::boolean(v, p, k);
        },
        [&] {
          r.token = db.strings_.add(token);
          last_token = r.token;
          r.sample = require_ref(sidx, sample, p, "sample", token);
          ego_refs.push_back(spill.add(ego));
          r.calibrated_sensor = require_ref(cidx, calib, p, "calibrated_sensor", token);
          r.filename = db.strings_.add(filename);
          const uint32_t row = row_id(db.sample_data_.size());
          if (r.is_key_frame)
            db.samples_[r.sample].data.emplace_back(db.calib_[r.calibrated_sensor].sensor, row);
          db.sample_data_.push_back(r);
          r = SampleDataRow();
          token = sample = ego = calib = filename = {};
        },
        [&] {
          db.sample_data_.clear();
          for (SampleRow& s : db.samples_) s.data.clear();
          ego_refs.clear();
          r = SampleDataRow();
          token = sample = ego = calib = filename = {};
        });
  }

  // Indexes the `token` member of every row (after the vector stopped growing).
  template <class Row>
  void index_tokens(const std::vector<Row>& rows, Table t) {
    db.index_[t].reserve(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) db.index_[t].insert(rows[i].token, row_id(i));
  }
};

NuScenesDb NuScenesDb::load(const std::string& root, const std::string& version) {
  NuScenesDb db;
  db.root_ = root;
  db.version_ = version;
  const std::string dir = root + "/" + version;
  DTCL_CHECK(std::filesystem::is_directory(dir), ErrorKind::kData, dir,
             "table directory not found");
  DbLoader loader{db, dir, {}};

  // Thread A: ego_pose. Thread B (this one): everything else. An error is
  // reported as a sequential load would: the first table in kTables order.
  auto ego = std::async(std::launch::async, [&loader] { loader.ego_poses(); });
  size_t stage = kSensor;
  std::exception_ptr other_error;
  std::vector<std::string_view> ego_refs;
  StringArena spill;
  try {
    simdjson::ondemand::parser parser;
    loader.sensors(parser);
    stage = kCalib;
    loader.calibrated_sensors(parser);
    stage = kLog;
    loader.logs(parser);
    loader.scenes_and_samples(parser, stage);
    stage = kSampleData;
    loader.sample_data(ego_refs, spill);
  } catch (...) {
    other_error = std::current_exception();
  }
  std::exception_ptr ego_error;
  try {
    ego.get();
  } catch (...) {
    ego_error = std::current_exception();
  }
  if (other_error && stage < kEgo) std::rethrow_exception(other_error);
  if (ego_error) std::rethrow_exception(ego_error);

  // The sample_data rows' ego_pose references (ego_refs may hold one more
  // entry than rows when the row after it failed its calibrated_sensor check).
  const std::string sd_path = loader.path(kSampleData);
  const TokenIndex& eidx = db.index_[kEgo];
  for (size_t i = 0; i < ego_refs.size(); ++i) {
    const uint32_t e = eidx.find(ego_refs[i]);
    if (e == kNone) {
      const std::string_view row =
          i < db.sample_data_.size() ? db.sample_data_[i].token : loader.last_token;
      require_ref(eidx, ego_refs[i], sd_path, "ego_pose", row);
    }
    if (i < db.sample_data_.size()) db.sample_data_[i].ego_pose = e;
  }
  if (other_error) std::rethrow_exception(other_error);
  return db;
}

uint32_t NuScenesDb::find(std::string_view table, std::string_view token) const {
  const size_t t = table_id(table);
  if (t == kNumTables) return kNone;
  if (t == kSampleData) {
    std::call_once(*sample_data_indexed_, [this] {
      TokenIndex& idx = index_[kSampleData];
      idx.reserve(sample_data_.size());
      for (size_t i = 0; i < sample_data_.size(); ++i) idx.insert(sample_data_[i].token, row_id(i));
    });
  }
  return index_[t].find(token);
}

uint32_t NuScenesDb::at(std::string_view table, std::string_view token) const {
  const uint32_t i = find(table, token);
  DTCL_CHECK(i != kNone, ErrorKind::kData, std::string(token), "unknown ", table, " token");
  return i;
}

uint32_t NuScenesDb::sample_data_of(uint32_t sample, const std::string& channel) const {
  for (const auto& [sensor, sd] : samples_.at(sample).data)
    if (sensors_[sensor].channel == channel) return sd;
  return kNone;
}

std::string NuScenesDb::path_of(uint32_t sd) const {
  const std::string_view f = sample_data_.at(sd).filename;
  std::string out;
  out.reserve(root_.size() + 1 + f.size());
  return out.append(root_).append(1, '/').append(f);
}

const std::string& NuScenesDb::channel_of(uint32_t sd) const {
  return sensors_[calib_[sample_data_.at(sd).calibrated_sensor].sensor].channel;
}

std::vector<uint32_t> NuScenesDb::scene_samples(const SceneRow& scene) const {
  std::vector<uint32_t> out;
  const uint32_t scene_row = find("scene", scene.token);
  if (scene.first_sample != kNone) {
    std::unordered_set<uint32_t> seen;
    for (uint32_t s = scene.first_sample; s != kNone && seen.insert(s).second;
         s = samples_[s].next) {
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
