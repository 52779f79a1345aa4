// A tiny nuScenes-layout dataset written by tests: one log / scene with
// `n` key frames, 6 cameras + LIDAR_TOP per frame, small JPEGs, .pcd.bin
// sweeps and a map expansion with one lane divider. Geometry (derived by
// hand in the tests that use it):
//   ego k at global (100 + 5k, 100, 0), yaw 0 (facing +x);
//   LIDAR_TOP at ego (1, 0, 1.8), yawed -90° (x right, y forward);
//   every camera at ego (1.5, 0, 1.5) looking forward, K = [[f,0,cx],[0,f,cy],[0,0,1]]
//   with f = W/2, cx = W/2, cy = H/2; CAM_BACK's ego pose is 0.5 m further
//   along +x than the key frame's (its own timestamp);
//   lane divider along global y = 102 (2 m left of the ego), x ∈ [50, 200].
#pragma once

#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/atomic_file.h"
#include "data/data_config.h"

namespace dtcl::test {

using io::make_dirs;
using io::write_file_atomic;

struct NuscWorld {
  int frames = 3;
  int width = 160;
  int height = 90;
  bool write_images = true;
  bool textured = false;  ///< blurred noise instead of a flat colour (benchmarks)
  std::string version = "v1.0-mini";
  std::string scene = "scene-0061";
  std::string location = "test-town";
  std::vector<std::string> cameras{"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT",
                                   "CAM_BACK",  "CAM_BACK_LEFT",   "CAM_BACK_RIGHT"};

  static std::string tok(const std::string& kind, int i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%04d", kind.c_str(), i);
    return buf;
  }

  /// A data config that reads the world written to `root`.
  data::DataConfig data_config(const std::string& root) const {
    data::DataConfig cfg;
    cfg.root = root;
    cfg.version = version;
    cfg.splits_file = root + "/splits.json";
    return cfg;
  }

  void write(const std::string& root) const {
    const std::string dir = root + "/" + version;
    make_dirs(dir);
    make_dirs(root + "/maps/expansion");
    make_dirs(root + "/samples/LIDAR_TOP");
    std::ostringstream sensor, calib, ego, sample, sd;
    const int nc = static_cast<int>(cameras.size());
    sensor << "[";
    calib << "[";
    for (int c = 0; c <= nc; ++c) {
      const bool lidar = c == nc;
      const std::string ch = lidar ? "LIDAR_TOP" : cameras[static_cast<size_t>(c)];
      if (c) sensor << ",", calib << ",";
      sensor << "{\"token\":\"" << tok("sensor", c) << "\",\"channel\":\"" << ch
             << "\",\"modality\":\"" << (lidar ? "lidar" : "camera") << "\"}";
      calib << "{\"token\":\"" << tok("calib", c) << "\",\"sensor_token\":\"" << tok("sensor", c)
            << "\",";
      if (lidar) {
        const double h = std::sqrt(0.5);
        calib << "\"translation\":[1.0,0.0,1.8],\"rotation\":[" << h << ",0.0,0.0," << -h
              << "],\"camera_intrinsic\":[]}";
      } else {
        const double f = width / 2.0;
        calib << "\"translation\":[1.5,0.0,1.5],\"rotation\":[0.5,-0.5,0.5,-0.5],"
              << "\"camera_intrinsic\":[[" << f << ",0.0," << width / 2.0 << "],[0.0," << f << ","
              << height / 2.0 << "],[0.0,0.0,1.0]]}";
      }
    }
    sensor << "]";
    calib << "]";
    ego << "[";
    sample << "[";
    sd << "[";
    int sd_row = 0, ego_row = 0;
    for (int k = 0; k < frames; ++k) {
      const long long ts = 1000000LL + 500000LL * k;
      if (k) sample << ",";
      sample << "{\"token\":\"" << tok("sample", k) << "\",\"timestamp\":" << ts
             << ",\"scene_token\":\"scene0000\",\"prev\":\"" << (k ? tok("sample", k - 1) : "")
             << "\",\"next\":\"" << (k + 1 < frames ? tok("sample", k + 1) : "") << "\"}";
      for (int c = 0; c <= nc; ++c) {
        const bool lidar = c == nc;
        const std::string ch = lidar ? "LIDAR_TOP" : cameras[static_cast<size_t>(c)];
        const double x = 100.0 + 5.0 * k + (ch == "CAM_BACK" ? 0.5 : 0.0);
        if (ego_row) ego << ",";
        ego << "{\"token\":\"" << tok("ego", ego_row) << "\",\"timestamp\":" << ts
            << ",\"rotation\":[1.0,0.0,0.0,0.0],\"translation\":[" << x << ",100.0,0.0]}";
        const std::string file = lidar ? "samples/LIDAR_TOP/" + tok("lidar", k) + ".pcd.bin"
                                       : "samples/" + ch + "/" + tok(ch, k) + ".jpg";
        if (sd_row) sd << ",";
        sd << "{\"token\":\"" << tok("sd", sd_row) << "\",\"sample_token\":\"" << tok("sample", k)
           << "\",\"ego_pose_token\":\"" << tok("ego", ego_row)
           << "\",\"calibrated_sensor_token\":\"" << tok("calib", c) << "\",\"filename\":\"" << file
           << "\",\"fileformat\":\"" << (lidar ? "pcd" : "jpg")
           << "\",\"width\":" << (lidar ? 0 : width) << ",\"height\":" << (lidar ? 0 : height)
           << ",\"timestamp\":" << ts << ",\"is_key_frame\":true,\"prev\":\"\",\"next\":\"\"}";
        ++sd_row;
        ++ego_row;
        if (lidar) {
          // Two points: 10.5 m ahead of the lidar (y) at z = -0.3, and one
          // 40 m ahead (beyond the 35 m depth cut).
          const float pts[10] = {0.0f, 10.5f, -0.3f, 7.0f, 1.0f, 0.0f, 40.0f, -0.3f, 5.0f, 2.0f};
          std::ofstream(root + "/" + file, std::ios::binary)
              .write(reinterpret_cast<const char*>(pts), sizeof pts);
        } else if (write_images) {
          make_dirs(root + "/samples/" + ch);
          cv::Mat img(height, width, CV_8UC3, cv::Scalar(40 + 10 * c, 90, 160));
          if (textured) {
            cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
            cv::GaussianBlur(img, img, cv::Size(7, 7), 2.0);
          }
          cv::imwrite(root + "/" + file, img);
        }
      }
    }
    ego << "]";
    sample << "]";
    sd << "]";
    write_file_atomic(dir + "/sensor.json", sensor.str());
    write_file_atomic(dir + "/calibrated_sensor.json", calib.str());
    write_file_atomic(dir + "/ego_pose.json", ego.str());
    write_file_atomic(dir + "/sample.json", sample.str());
    write_file_atomic(dir + "/sample_data.json", sd.str());
    write_file_atomic(dir + "/log.json",
                      "[{\"token\":\"log0000\",\"logfile\":\"l\",\"vehicle\":\"v\","
                      "\"date_captured\":\"2018-01-01\",\"location\":\"" +
                          location + "\"}]");
    std::ostringstream scene_json;
    scene_json << "[{\"token\":\"scene0000\",\"name\":\"" << scene
               << "\",\"description\":\"\",\"log_token\":\"log0000\",\"nbr_samples\":" << frames
               << ",\"first_sample_token\":\"" << tok("sample", 0) << "\",\"last_sample_token\":\""
               << tok("sample", frames - 1) << "\"}]";
    write_file_atomic(dir + "/scene.json", scene_json.str());
    write_file_atomic(
        root + "/maps/expansion/" + location + ".json",
        "{\"version\":\"1.3\",\"canvas_edge\":[300,300],"
        "\"node\":[{\"token\":\"a\",\"x\":50,\"y\":102},{\"token\":\"b\",\"x\":200,"
        "\"y\":102}],\"line\":[{\"token\":\"l\",\"node_tokens\":[\"a\",\"b\"]}],"
        "\"polygon\":[],\"road_divider\":[],\"lane_divider\":[{\"token\":\"d\","
        "\"line_token\":\"l\"}],\"ped_crossing\":[],\"road_segment\":[],\"lane\":[]}");
    write_file_atomic(root + "/splits.json",
                      "{\"train\":[\"" + scene + "\"],\"val\":[\"" + scene + "\"]}");
  }
};

}  // namespace dtcl::test
