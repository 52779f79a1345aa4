#include "synth/av2_log_writer.h"

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "synth/feather_writer.h"

namespace dtcl::synth {

using namespace data::av2;

namespace {

// Appends qw..qz, tx_m..tz_m columns for `poses`.
void add_pose_columns(FeatherWriter& w, const std::vector<Pose3>& poses) {
  std::vector<double> c[7];
  for (const Pose3& p : poses) {
    const Eigen::Quaterniond q = p.rotation.normalized();
    const double v[7] = {
        q.w(), q.x(), q.y(), q.z(), p.translation.x(), p.translation.y(), p.translation.z()};
    for (int i = 0; i < 7; ++i) c[i].push_back(v[i]);
  }
  const char* names[7] = {"qw", "qx", "qy", "qz", "tx_m", "ty_m", "tz_m"};
  for (int i = 0; i < 7; ++i) w.add(names[i], c[i]);
}

}  // namespace

Av2LogWriter::Av2LogWriter(std::string log_dir) : dir_(std::move(log_dir)) {
  id_ = std::filesystem::path(dir_).lexically_normal().filename().string();
  io::make_dirs(dir_ + "/calibration");
  io::make_dirs(dir_ + "/map");
  io::make_dirs(dir_ + "/sensors/lidar");
}

void Av2LogWriter::write_calibration(const Calibration& calib) const {
  std::vector<std::string> names;
  std::vector<Pose3> poses;
  for (const auto& [name, pose] : calib.sensor2ego) {
    names.push_back(name);
    poses.push_back(pose);
  }
  FeatherWriter ext;
  ext.add_strings("sensor_name", names);
  add_pose_columns(ext, poses);
  ext.write(dir_ + "/calibration/egovehicle_SE3_sensor.feather");

  std::vector<std::string> cams;
  std::vector<double> fx, fy, cx, cy, k0;
  std::vector<uint16_t> h, w;
  for (const auto& [name, k] : calib.intrinsics) {
    cams.push_back(name);
    fx.push_back(k.K(0, 0));
    fy.push_back(k.K(1, 1));
    cx.push_back(k.K(0, 2));
    cy.push_back(k.K(1, 2));
    k0.push_back(0.0);
    h.push_back(static_cast<uint16_t>(k.height));
    w.push_back(static_cast<uint16_t>(k.width));
  }
  FeatherWriter in;
  in.add_strings("sensor_name", cams).add("fx_px", fx).add("fy_px", fy).add("cx_px", cx);
  in.add("cy_px", cy).add("k1", k0).add("k2", k0).add("k3", k0);
  in.add("height_px", h).add("width_px", w);
  in.write(dir_ + "/calibration/intrinsics.feather");
}

void Av2LogWriter::write_poses(const std::vector<int64_t>& timestamps_ns,
                               const std::vector<Pose3>& ego2city) const {
  DTCL_CHECK(timestamps_ns.size() == ego2city.size(), ErrorKind::kData, dir_, timestamps_ns.size(),
             " timestamps for ", ego2city.size(), " poses");
  FeatherWriter w;
  w.add("timestamp_ns", timestamps_ns);
  add_pose_columns(w, ego2city);
  w.write(dir_ + "/city_SE3_egovehicle.feather");
}

void Av2LogWriter::write_sweep(int64_t timestamp_ns, const LidarSweep& sweep) const {
  const size_t n = sweep.xyz.size() / 3;
  std::vector<float> x(n), y(n), z(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = sweep.xyz[3 * i];
    y[i] = sweep.xyz[3 * i + 1];
    z[i] = sweep.xyz[3 * i + 2];
  }
  std::vector<uint8_t> intensity = sweep.intensity;
  intensity.resize(n, 0);
  FeatherWriter w;
  w.add_float16("x", x).add_float16("y", y).add_float16("z", z);
  w.add("intensity", intensity).add("laser_number", std::vector<uint8_t>(n, 0));
  w.add("offset_ns", std::vector<int32_t>(n, 0));
  w.write(dir_ + "/sensors/lidar/" + std::to_string(timestamp_ns) + ".feather");
}

void Av2LogWriter::write_image(const std::string& camera, int64_t timestamp_ns,
                               const std::vector<uint8_t>& bgr, int width, int height) const {
  DTCL_CHECK(bgr.size() == static_cast<size_t>(width) * static_cast<size_t>(height) * 3,
             ErrorKind::kData, camera, "expected ", width, "x", height, "x3 pixels, got ",
             bgr.size());
  const std::string dir = dir_ + "/sensors/cameras/" + camera;
  io::make_dirs(dir);
  const std::string path = dir + "/" + std::to_string(timestamp_ns) + ".jpg";
  cv::Mat img(height, width, CV_8UC3, const_cast<uint8_t*>(bgr.data()));
  std::vector<uint8_t> buf;
  DTCL_CHECK(cv::imencode(".jpg", img, buf), ErrorKind::kIo, path, "JPEG encoding failed");
  io::write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

void Av2LogWriter::write_map(const std::string& json_text, const std::string& city) const {
  io::write_file_atomic(dir_ + "/map/log_map_archive_" + id_ + "____" + city + "_city_0.json",
                        json_text);
}

}  // namespace dtcl::synth
