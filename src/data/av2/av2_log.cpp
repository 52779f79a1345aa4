#include "data/av2/av2_log.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "data/av2/feather_table.h"
#include "data/camera_projection.h"

namespace dtcl::data::av2 {

namespace fs = std::filesystem;

const std::vector<std::string>& ring_cameras() {
  static const std::vector<std::string> kCams = {
      "ring_front_center", "ring_front_right", "ring_front_left", "ring_rear_right",
      "ring_rear_left",    "ring_side_right",  "ring_side_left"};
  return kCams;
}

const std::vector<std::string>& excluded_logs() {
  static const std::vector<std::string> kLogs = {
      // official map-change logs (av2 map README)
      "75e8adad-50a6-3245-8726-5e612db3d165", "54bc6dbc-ebfb-3fba-b5b3-57f88b4b79ca",
      "af170aac-8465-3d7b-82c5-64147e94af7d", "6e106cf8-f6dd-38f6-89c8-9be7a71e7275",
      // failures observed by MapTR's converter
      "01bb304d-7bd8-35f8-bbef-7086b688e35e", "453e5558-6363-38e3-bf9b-42b5ba0a6f1d"};
  return kLogs;
}

bool is_excluded_log(const std::string& log_id) {
  const auto& l = excluded_logs();
  return std::find(l.begin(), l.end(), log_id) != l.end();
}

namespace {

std::vector<Pose3> read_poses(const feather::FeatherTable& t, const std::string& where) {
  auto qw = t.column<double>("qw"), qx = t.column<double>("qx");
  auto qy = t.column<double>("qy"), qz = t.column<double>("qz");
  auto tx = t.column<double>("tx_m"), ty = t.column<double>("ty_m");
  auto tz = t.column<double>("tz_m");
  std::vector<Pose3> out;
  out.reserve(qw.size());
  for (size_t i = 0; i < qw.size(); ++i) {
    out.push_back(Pose3::from_wxyz({qw[i], qx[i], qy[i], qz[i]}, {tx[i], ty[i], tz[i]}, where));
  }
  return out;
}

}  // namespace

Calibration read_calibration(const std::string& log_dir) {
  Calibration c;
  const std::string ext_path = log_dir + "/calibration/egovehicle_SE3_sensor.feather";
  feather::FeatherTable ext = feather::read_feather(ext_path);
  auto names = ext.column<std::string>("sensor_name");
  std::vector<Pose3> poses = read_poses(ext, ext_path);
  for (size_t i = 0; i < names.size(); ++i) c.sensor2ego[names[i]] = poses[i];

  const std::string int_path = log_dir + "/calibration/intrinsics.feather";
  if (!fs::exists(int_path)) return c;  // e.g. lidar-only test logs
  feather::FeatherTable in = feather::read_feather(int_path);
  auto cams = in.column<std::string>("sensor_name");
  auto fx = in.column<double>("fx_px"), fy = in.column<double>("fy_px");
  auto cx = in.column<double>("cx_px"), cy = in.column<double>("cy_px");
  auto h = in.column<int32_t>("height_px"), w = in.column<int32_t>("width_px");
  for (size_t i = 0; i < cams.size(); ++i) {
    CameraIntrinsics k;
    k.K << fx[i], 0.0, cx[i], 0.0, fy[i], cy[i], 0.0, 0.0, 1.0;
    k.width = w[i];
    k.height = h[i];
    c.intrinsics[cams[i]] = k;
  }
  return c;
}

PoseTable::PoseTable(const std::string& path) : path_(path) {
  feather::FeatherTable t = feather::read_feather(path);
  auto ts = t.column<int64_t>("timestamp_ns");
  std::vector<Pose3> poses = read_poses(t, path);
  for (size_t i = 0; i < ts.size(); ++i) poses_[ts[i]] = poses[i];
}

const Pose3& PoseTable::at(int64_t timestamp_ns) const {
  auto it = poses_.find(timestamp_ns);
  DTCL_CHECK(it != poses_.end(), ErrorKind::kData, path_, "no ego pose at timestamp ",
             timestamp_ns);
  return it->second;
}

std::vector<int64_t> list_timestamps(const std::string& dir, const std::string& ext) {
  std::vector<int64_t> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file() || e.path().extension() != ext) continue;
    const std::string stem = e.path().stem().string();
    if (stem.empty() || stem.size() > 19 ||
        !std::all_of(stem.begin(), stem.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
      continue;
    }
    out.push_back(std::strtoll(stem.c_str(), nullptr, 10));
  }
  std::sort(out.begin(), out.end());
  return out;
}

int64_t closest_within(const std::vector<int64_t>& sorted, int64_t t, int64_t tolerance_ns) {
  auto it = std::lower_bound(sorted.begin(), sorted.end(), t);
  int64_t best = -1;
  uint64_t best_d = 0;
  auto consider = [&](std::vector<int64_t>::const_iterator c) {
    uint64_t d = *c >= t ? static_cast<uint64_t>(*c - t) : static_cast<uint64_t>(t - *c);
    if (best < 0 || d < best_d) {
      best = *c;
      best_d = d;
    }
  };
  if (it != sorted.begin()) consider(std::prev(it));  // earlier first: wins ties
  if (it != sorted.end()) consider(it);
  if (best < 0 || best_d > static_cast<uint64_t>(tolerance_ns)) return -1;
  return best;
}

LidarSweep read_sweep(const std::string& path) {
  feather::FeatherTable t = feather::read_feather(path);
  auto x = t.column<float>("x"), y = t.column<float>("y"), z = t.column<float>("z");
  LidarSweep s;
  s.xyz.resize(3 * x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    s.xyz[3 * i] = x[i];
    s.xyz[3 * i + 1] = y[i];
    s.xyz[3 * i + 2] = z[i];
  }
  if (t.has_column("intensity")) s.intensity = t.column<uint8_t>("intensity");
  return s;
}

Av2Log::Av2Log(const std::string& log_dir, Av2LogOptions opt)
    : dir_(log_dir), opt_(std::move(opt)) {
  id_ = fs::path(log_dir).lexically_normal().filename().string();
  if (id_.empty()) id_ = fs::path(log_dir).lexically_normal().parent_path().filename().string();
  calib_ = read_calibration(log_dir);
  poses_ = PoseTable(log_dir + "/city_SE3_egovehicle.feather");
  for (const std::string& cam : opt_.cameras) {
    DTCL_CHECK(calib_.sensor2ego.count(cam) && calib_.intrinsics.count(cam), ErrorKind::kData,
               log_dir + "/calibration", "no calibration for camera '", cam, "'");
  }

  std::vector<std::string> maps;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(log_dir + "/map", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("log_map_archive_", 0) == 0 && e.path().extension() == ".json") {
      maps.push_back(e.path().string());
    }
  }
  DTCL_CHECK(maps.size() == 1, ErrorKind::kData, log_dir + "/map",
             "expected exactly one log_map_archive_*.json, found ", maps.size());
  map_path_ = maps[0];
  // log_map_archive_<log>____<CITY>_city_<n>.json
  const std::string stem = fs::path(map_path_).stem().string();
  size_t p = stem.rfind("____");
  if (p != std::string::npos) city_ = stem.substr(p + 4, stem.find('_', p + 4) - (p + 4));

  std::vector<std::vector<int64_t>> cam_stamps;
  for (const std::string& cam : opt_.cameras) {
    cam_stamps.push_back(list_timestamps(log_dir + "/sensors/cameras/" + cam, ".jpg"));
  }
  for (int64_t lidar : list_timestamps(log_dir + "/sensors/lidar", ".feather")) {
    Av2Frame f;
    f.lidar_ns = lidar;
    for (const auto& stamps : cam_stamps) {
      int64_t c = closest_within(stamps, lidar, opt_.sync_tolerance_ns);
      if (c < 0) break;
      f.camera_ns.push_back(c);
    }
    if (f.camera_ns.size() != opt_.cameras.size()) {
      ++dropped_;
      continue;
    }
    frames_.push_back(std::move(f));
  }
}

std::string Av2Log::lidar_path(int64_t lidar_ns) const {
  return dir_ + "/sensors/lidar/" + std::to_string(lidar_ns) + ".feather";
}

std::string Av2Log::image_path(const std::string& camera, int64_t image_ns) const {
  return dir_ + "/sensors/cameras/" + camera + "/" + std::to_string(image_ns) + ".jpg";
}

FrameInfo Av2Log::frame_info(const Av2Frame& frame, int frame_index) const {
  FrameInfo f;
  f.token = id_ + "_" + std::to_string(frame.lidar_ns);
  f.scene = id_;
  f.frame_index = frame_index;
  f.timestamp_us = frame.lidar_ns / 1000;
  f.location = city_;
  f.ego2global = poses_.at(frame.lidar_ns);
  f.lidar_path = lidar_path(frame.lidar_ns);
  f.lidar_format = LidarFormat::kAv2Feather;
  const Pose3 global2model = f.ego2global.inverse();  // model frame = ego frame
  for (size_t c = 0; c < opt_.cameras.size(); ++c) {
    const std::string& name = opt_.cameras[c];
    const CameraIntrinsics& k = calib_.intrinsics.at(name);
    CameraInfo cam;
    cam.name = name;
    cam.image_path = image_path(name, frame.camera_ns[c]);
    cam.width = k.width;
    cam.height = k.height;
    cam.intrinsics = k.K;
    cam.cam2ego = calib_.sensor2ego.at(name);
    cam.ego2global = poses_.at(frame.camera_ns[c]);
    cam.cam2model = global2model * cam.ego2global * cam.cam2ego;
    cam.model2img = model2img(cam.intrinsics, cam.cam2model);
    f.cameras.push_back(std::move(cam));
  }
  return f;
}

}  // namespace dtcl::data::av2
