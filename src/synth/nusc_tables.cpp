#include "synth/nusc_tables.h"

#include <Eigen/Geometry>
#include <cmath>
#include <map>

#include "core/io/atomic_file.h"
#include "synth/synth_random.h"

namespace dtcl::synth {
namespace {

using nlohmann::json;

json quat(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }
json vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

enum TokenKind : uint64_t {
  kSensor = 1,
  kCalib,
  kLog,
  kScene,
  kSample,
  kSampleData,
  kInstance,
  kAnnotation,
  kCategory,
  kAttribute,
  kMap
};

}  // namespace

const char* NuscTables::channel(int c) {
  static const char* kChannels[kNumChannels] = {"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT",
                                                "CAM_BACK",  "CAM_BACK_LEFT",   "CAM_BACK_RIGHT",
                                                "LIDAR_TOP"};
  return kChannels[c];
}

std::string NuscTables::token(uint64_t kind, uint64_t a, uint64_t b, uint64_t c) const {
  return token32(mix(seed_, kind, a, b, c));
}

NuscTables::NuscTables(uint64_t seed, const Rig& rig) : seed_(seed), rig_(rig) {
  for (json* t : {&scene_, &sample_, &sample_data_, &ego_pose_, &calibrated_sensor_, &sensor_,
                  &log_, &instance_, &sample_annotation_, &category_, &attribute_, &visibility_}) {
    *t = json::array();
  }
  for (int c = 0; c < kNumChannels; ++c) {
    sensor_.push_back({{"token", token(kSensor, c)},
                       {"channel", channel(c)},
                       {"modality", c < 6 ? "camera" : "lidar"}});
  }
  const char* cats[][2] = {{"vehicle.car", "Vehicle designed primarily for personal use."},
                           {"vehicle.truck", "Vehicles primarily designed to haul cargo."}};
  for (int i = 0; i < 2; ++i) {
    category_.push_back({{"token", token(kCategory, i)},
                         {"name", cats[i][0]},
                         {"description", cats[i][1]},
                         {"index", i}});
  }
  const char* attrs[] = {"vehicle.moving", "vehicle.stopped", "vehicle.parked"};
  for (int i = 0; i < 3; ++i) {
    attribute_.push_back(
        {{"token", token(kAttribute, i)}, {"name", attrs[i]}, {"description", ""}});
  }
  const char* vis[][2] = {{"v0-40", "visibility of whole object is between 0 and 40%"},
                          {"v40-60", "visibility of whole object is between 40 and 60%"},
                          {"v60-80", "visibility of whole object is between 60 and 80%"},
                          {"v80-100", "visibility of whole object is between 80 and 100%"}};
  for (int i = 0; i < 4; ++i) {
    visibility_.push_back(
        {{"token", std::to_string(i + 1)}, {"level", vis[i][0]}, {"description", vis[i][1]}});
  }
}

std::string NuscTables::sample_token(uint64_t si, int f, int n) const {
  return f < 0 || f >= n ? std::string() : token(kSample, si, f);
}

void NuscTables::add_calibrations(uint64_t si) {
  for (int c = 0; c < kNumChannels; ++c) {
    const Pose3& p = c < 6 ? rig_.cameras[c].cam2ego : rig_.lidar2ego;
    json K = json::array();
    if (c < 6) {
      const auto& k = rig_.cameras[c].K;
      K = {{k(0, 0), k(0, 1), k(0, 2)}, {k(1, 0), k(1, 1), k(1, 2)}, {k(2, 0), k(2, 1), k(2, 2)}};
    }
    calibrated_sensor_.push_back({{"token", token(kCalib, si, c)},
                                  {"sensor_token", token(kSensor, c)},
                                  {"translation", vec3(p.translation)},
                                  {"rotation", quat(p.rotation)},
                                  {"camera_intrinsic", K}});
  }
}

void NuscTables::add_samples(uint64_t si, const std::string& scene_token,
                             const std::vector<std::array<Capture, kNumChannels>>& captures) {
  const int n = static_cast<int>(captures.size());
  auto sd_token = [&](int f, int c) {
    return f < 0 || f >= n ? std::string() : token(kSampleData, si, f, c);
  };
  for (int f = 0; f < n; ++f) {
    sample_.push_back({{"token", sample_token(si, f, n)},
                       {"timestamp", captures[f][6].timestamp},
                       {"scene_token", scene_token},
                       {"prev", sample_token(si, f - 1, n)},
                       {"next", sample_token(si, f + 1, n)}});
    for (int c = 0; c < kNumChannels; ++c) {
      const Capture& cap = captures[f][c];
      const std::string t = sd_token(f, c);
      sample_data_.push_back({{"token", t},
                              {"sample_token", sample_token(si, f, n)},
                              {"ego_pose_token", t},
                              {"calibrated_sensor_token", token(kCalib, si, c)},
                              {"timestamp", cap.timestamp},
                              {"fileformat", c < 6 ? "jpg" : "pcd"},
                              {"is_key_frame", true},
                              {"height", cap.height},
                              {"width", cap.width},
                              {"filename", cap.filename},
                              {"prev", sd_token(f - 1, c)},
                              {"next", sd_token(f + 1, c)}});
      ego_pose_.push_back({{"token", t},
                           {"timestamp", cap.timestamp},
                           {"rotation", quat(cap.ego2global.rotation)},
                           {"translation", vec3(cap.ego2global.translation)}});
    }
  }
}

void NuscTables::add_annotations(uint64_t si,
                                 const std::vector<std::vector<Annotation>>& annotations) {
  // Vehicles: one instance per vehicle with a chain over the frames where
  // it is annotated.
  const int n = static_cast<int>(annotations.size());
  std::map<int, std::vector<std::pair<int, const Annotation*>>> tracks;
  for (int f = 0; f < n; ++f) {
    for (const auto& a : annotations[f]) tracks[a.vehicle].push_back({f, &a});
  }
  for (const auto& [vid, list] : tracks) {
    const std::string inst = token(kInstance, si, vid);
    auto ann_token = [&](size_t k) {
      return k >= list.size() ? std::string() : token(kAnnotation, si, vid, list[k].first);
    };
    for (size_t k = 0; k < list.size(); ++k) {
      const Annotation& a = *list[k].second;
      const Eigen::Quaterniond q(Eigen::AngleAxisd(a.yaw, Eigen::Vector3d::UnitZ()));
      sample_annotation_.push_back({{"token", ann_token(k)},
                                    {"sample_token", sample_token(si, list[k].first, n)},
                                    {"instance_token", inst},
                                    {"visibility_token", "4"},
                                    {"attribute_tokens", {token(kAttribute, a.moving ? 0 : 1)}},
                                    {"translation", vec3(a.centre)},
                                    {"size", {a.width, a.length, a.height}},
                                    {"rotation", quat(q)},
                                    {"prev", k == 0 ? std::string() : ann_token(k - 1)},
                                    {"next", ann_token(k + 1)},
                                    {"num_lidar_pts", -1},
                                    {"num_radar_pts", 0}});
    }
    instance_.push_back({{"token", inst},
                         {"category_token", token(kCategory, list.front().second->truck ? 1 : 0)},
                         {"nbr_annotations", list.size()},
                         {"first_annotation_token", ann_token(0)},
                         {"last_annotation_token", ann_token(list.size() - 1)}});
  }
}

void NuscTables::add_scene(const ScenePlan& sc,
                           const std::vector<std::array<Capture, kNumChannels>>& captures,
                           const std::vector<std::vector<Annotation>>& annotations,
                           const std::string& location) {
  const uint64_t si = static_cast<uint64_t>(sc.index);
  const std::string log_token = token(kLog, si), scene_token = token(kScene, si);
  log_locations_.emplace_back(log_token, location);
  log_.push_back({{"token", log_token},
                  {"logfile", "synth-" + sc.name},
                  {"vehicle", "synth-ego"},
                  {"date_captured", "2020-09-13"},
                  {"location", location}});
  add_calibrations(si);
  add_samples(si, scene_token, captures);
  add_annotations(si, annotations);
  const int n = static_cast<int>(captures.size());
  scene_.push_back({{"token", scene_token},
                    {"log_token", log_token},
                    {"nbr_samples", n},
                    {"first_sample_token", sample_token(si, 0, n)},
                    {"last_sample_token", sample_token(si, n - 1, n)},
                    {"name", sc.name},
                    {"description", "synthetic drive, seed " + std::to_string(seed_)}});
}

void NuscTables::add_map(const std::string& filename, const std::string& location) {
  maps_.emplace_back(filename, location);
}

void NuscTables::write(const std::string& dir) const {
  io::make_dirs(dir);
  json map = json::array();
  for (size_t m = 0; m < maps_.size(); ++m) {
    json logs = json::array();
    for (const auto& [log, location] : log_locations_) {
      if (location == maps_[m].second) logs.push_back(log);
    }
    map.push_back({{"token", token(kMap, m)},
                   {"log_tokens", logs},
                   {"category", "semantic_prior"},
                   {"filename", maps_[m].first}});
  }
  const std::pair<const char*, const json*> tables[] = {{"attribute", &attribute_},
                                                        {"calibrated_sensor", &calibrated_sensor_},
                                                        {"category", &category_},
                                                        {"ego_pose", &ego_pose_},
                                                        {"instance", &instance_},
                                                        {"log", &log_},
                                                        {"map", &map},
                                                        {"sample", &sample_},
                                                        {"sample_annotation", &sample_annotation_},
                                                        {"sample_data", &sample_data_},
                                                        {"scene", &scene_},
                                                        {"sensor", &sensor_},
                                                        {"visibility", &visibility_}};
  for (const auto& [name, table] : tables) {
    io::write_file_atomic(dir + "/" + name + ".json", table->dump(1));
  }
}

}  // namespace dtcl::synth
