#include "data/nuscenes/nuscenes_dataset.h"

#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>
#include <stdexcept>

#include "core/error.h"
#include "core/log.h"
#include "data/camera_projection.h"
#include "data/nuscenes/can_bus_expansion.h"
#include "data/nuscenes/geographic_splits.h"
#include "data/nuscenes/official_splits.h"
#include "data/splits_file.h"

namespace dtcl::data::nusc {

const std::vector<std::string>& default_cameras() {
  static const std::vector<std::string> cams{"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT",
                                             "CAM_BACK",  "CAM_BACK_LEFT",   "CAM_BACK_RIGHT"};
  return cams;
}

std::vector<std::string> split_scenes(const std::string& splits_file, const std::string& split,
                                      const std::string& version, SplitScheme scheme) {
  std::string name = split;
  std::vector<std::string> out;
  if (splits_file.empty() && scheme == SplitScheme::kGeographic) {
    // The lists name trainval scenes; on v1.0-mini the reader keeps the
    // listed scenes it has (8 train, 2 val).
    const auto& all = geographic_split_numbers();
    auto it = all.find(split);
    DTCL_CHECK(it != all.end(), ErrorKind::kConfig, "data.split_scheme",
               "the geographic scheme has splits train and val, not '", split, "'");
    for (int n : it->second) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "scene-%04d", n);
      out.emplace_back(buf);
    }
    return out;
  }
  if (splits_file.empty()) {
    if (version == "v1.0-mini" && (split == "train" || split == "val")) name = "mini_" + split;
    const auto& all = official_split_numbers();
    auto it = all.find(name);
    DTCL_CHECK(it != all.end(), ErrorKind::kConfig, "data.val_split", "unknown split '", split,
               "' (expected train, val, test, mini_train or mini_val)");
    for (int n : it->second) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "scene-%04d", n);
      out.emplace_back(buf);
    }
    return out;
  }
  return read_split_list(splits_file, name, scheme);
}

NuScenesDataset::NuScenesDataset(const DataConfig& cfg, const std::string& split)
    : NuScenesDataset(cfg, split,
                      std::make_shared<const NuScenesDb>(NuScenesDb::load(cfg.root, cfg.version))) {
}

NuScenesDataset::NuScenesDataset(const DataConfig& cfg, const std::string& split,
                                 std::shared_ptr<const NuScenesDb> db)
    : cfg_(cfg), split_(split), db_(std::move(db)) {
  if (cfg_.cameras.empty()) cfg_.cameras = default_cameras();
  build(split);
}

std::string NuScenesDataset::sample_token(size_t i) const {
  return db_->samples()[keys_.at(i).sample].token;
}

std::string NuScenesDataset::name() const {
  // The geographic scheme names other scenes under the same split names.
  return "nuscenes:" + cfg_.version + ":" + split_ +
         (cfg_.split_scheme == SplitScheme::kGeographic ? ":geographic" : "");
}

void NuScenesDataset::build(const std::string& split) {
  const std::vector<std::string> names =
      split_scenes(cfg_.splits_file, split, cfg_.version, cfg_.split_scheme);
  const std::set<std::string> wanted(names.begin(), names.end());
  const auto& samples = db_->samples();
  std::vector<uint32_t> scene_rows;
  for (uint32_t r = 0; r < db_->scenes().size(); ++r) {
    const SceneRow& sc = db_->scenes()[r];
    if (!wanted.count(sc.name)) continue;
    scene_rows.push_back(r);
    const std::vector<uint32_t> chain = db_->scene_samples(sc);
    for (size_t i = 0; i < chain.size(); ++i) {
      const uint32_t s = chain[i];
      if (cfg_.skip_bad_samples) {
        bool ok = db_->sample_data_of(s, "LIDAR_TOP") != kNone;
        for (const std::string& cam : cfg_.cameras) {
          const uint32_t sd = db_->sample_data_of(s, cam);
          ok = ok && sd != kNone && std::filesystem::exists(db_->path_of(sd));
        }
        if (!ok) {
          ++skipped_;
          continue;
        }
      }
      Key k;
      k.sample = s;
      k.frame_index = static_cast<int>(i);
      // History: the previous key frames of the scene; at the scene start the
      // oldest available frame (the current one) is repeated.
      size_t back = i;
      for (int h = 0; h < cfg_.history_frames; ++h) {
        if (back > 0) --back;
        k.history.push_back(chain[back]);
      }
      keys_.push_back(std::move(k));
    }
  }
  (void)samples;
  if (skipped_ > 0)
    log::warn("nuScenes ", split, ": skipped ", skipped_,
              " samples with a missing camera, sweep or image file");
  load_can_bus(scene_rows);
}

void NuScenesDataset::load_can_bus(const std::vector<uint32_t>& scenes) {
  if (cfg_.can_bus == CanBusSource::kNone) return;
  const std::string dir = cfg_.can_bus_dir.empty() ? db_->root() + "/can_bus" : cfg_.can_bus_dir;
  if (!std::filesystem::is_directory(dir)) {
    DTCL_CHECK(cfg_.can_bus != CanBusSource::kRequired, ErrorKind::kData, dir,
               "CAN-bus expansion folder not found (data.can_bus: required; unpack the "
               "expansion's can_bus.zip there or set data.can_bus_dir)");
    log::info("nuScenes ", split_, ": no CAN-bus expansion at ", dir,
              " (data.can_bus: auto): can_bus[7:16] are zeros");
    return;
  }
  size_t with = 0, without = 0;
  for (uint32_t r : scenes) {
    const SceneRow& sc = db_->scenes()[r];
    const std::string path = can_pose_path(dir, sc.name);
    std::vector<CanPoseMessage> msgs;
    // MapTR's converter: no CAN data (blacklist, bad name, no file) → zeros.
    if (!can_bus_unavailable(sc.name) && std::filesystem::exists(path))
      msgs = read_can_pose_messages(path);
    ++(msgs.empty() ? without : with);
    for (uint32_t s : db_->scene_samples(sc))
      can_signals_[s] =
          msgs.empty() ? CanSignals{} : maptr_can_signals(msgs, db_->samples()[s].timestamp);
  }
  log::info("nuScenes ", split_, ": can_bus[7:16] from the CAN-bus expansion ", dir, " (", with,
            " scenes with pose messages, ", without, " without: zeros, as MapTR)");
}

FrameInfo NuScenesDataset::frame(uint32_t s, int frame_index) const {
  const NuScenesDb& db = *db_;
  const SampleRow& row = db.samples().at(s);
  FrameInfo f;
  f.token = row.token;
  const SceneRow& scene = db.scenes().at(row.scene);
  f.scene = scene.name;
  f.frame_index = frame_index;
  f.timestamp_us = row.timestamp;
  f.location = db.location_of(scene);
  const uint32_t lidar = db.sample_data_of(s, "LIDAR_TOP");
  DTCL_CHECK(lidar != kNone, ErrorKind::kData, row.token, "sample has no LIDAR_TOP key frame");
  const SampleDataRow& lsd = db.sample_data()[lidar];
  f.model2ego = db.calibrated_sensors()[lsd.calibrated_sensor].sensor2ego;
  f.ego2global = db.ego_poses()[lsd.ego_pose].ego2global;
  f.lidar_path = db.path_of(lidar);
  f.lidar_format = LidarFormat::kNuscPcdBin;
  const Pose3 global2model = (f.ego2global * f.model2ego).inverse();
  DTCL_CHECK(!cfg_.cameras.empty(), ErrorKind::kConfig, "data.cameras", "no cameras configured");
  for (const std::string& cam : cfg_.cameras) {
    const uint32_t sd = db.sample_data_of(s, cam);
    DTCL_CHECK(sd != kNone, ErrorKind::kData, row.token, "sample has no ", cam, " key frame");
    const SampleDataRow& csd = db.sample_data()[sd];
    const CalibratedSensorRow& cs = db.calibrated_sensors()[csd.calibrated_sensor];
    DTCL_CHECK(cs.has_intrinsic, ErrorKind::kData, cs.token, "calibrated_sensor of ", cam,
               " has no camera_intrinsic");
    CameraInfo c;
    c.name = cam;
    c.image_path = db.path_of(sd);
    c.width = csd.width;
    c.height = csd.height;
    for (int i = 0; i < 9; ++i) c.intrinsics(i / 3, i % 3) = cs.intrinsic[static_cast<size_t>(i)];
    c.cam2ego = cs.sensor2ego;
    c.ego2global = db.ego_poses()[csd.ego_pose].ego2global;
    // Each camera through its own ego pose (MapTR's lidar2img).
    c.cam2model = global2model * c.ego2global * c.cam2ego;
    c.model2img = model2img(c.intrinsics, c.cam2model);
    f.cameras.push_back(std::move(c));
  }
  if (auto it = can_signals_.find(s); it != can_signals_.end())
    f.can_bus = maptr_can_bus(f.ego2global, it->second);
  return f;
}

std::vector<MapInstance> NuScenesDataset::frame_gt(const FrameInfo& f) const {
  if (const auto* cached = cached_gt(f.token)) return *cached;
  std::shared_ptr<const map::NuscMap> m;
  {
    std::lock_guard<std::mutex> lock(maps_mutex_);
    auto it = maps_.find(f.location);
    if (it == maps_.end()) {
      // Loaded on first use (a few seconds for a real city map).
      auto loaded = std::make_shared<const map::NuscMap>(
          map::NuscMap::load(db_->root() + "/maps/expansion/" + f.location + ".json"));
      it = maps_.emplace(f.location, std::move(loaded)).first;
    }
    m = it->second;
  }
  map::MapGtOptions opt;
  opt.patch_w = cfg_.pc_range[2] - cfg_.pc_range[0];
  opt.patch_h = cfg_.pc_range[3] - cfg_.pc_range[1];
  opt.classes = cfg_.classes;
  return m->extract_gt(f.ego2global * f.model2ego, opt);
}

Sample NuScenesDataset::sample(size_t i) const {
  if (i >= keys_.size())
    throw std::out_of_range("NuScenesDataset::sample: index " + std::to_string(i) +
                            " >= " + std::to_string(keys_.size()));
  const Key& k = keys_[i];
  Sample s;
  s.current = frame(k.sample, k.frame_index);
  s.gt = frame_gt(s.current);
  const Pose3 cur2global = s.current.ego2global * s.current.model2ego;
  const Pose3 global2cur = cur2global.inverse();
  for (size_t h = 0; h < k.history.size(); ++h) {
    const int idx = std::max(0, k.frame_index - static_cast<int>(h) - 1);
    FrameInfo hf = k.history[h] == k.sample ? s.current : frame(k.history[h], idx);
    if (k.history[h] == k.sample) hf.frame_index = k.frame_index;
    const Pose3 h2c = global2cur * (hf.ego2global * hf.model2ego);
    s.history2current.push_back(h2c);
    s.history2current_se2.push_back(Pose2::from_pose3(h2c));
    s.history_gt.push_back(k.history[h] == k.sample ? s.gt : frame_gt(hf));
    s.history.push_back(std::move(hf));
  }
  return s;
}

}  // namespace dtcl::data::nusc
