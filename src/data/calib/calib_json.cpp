#include "data/calib/calib_json.h"

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/camera_projection.h"

namespace dtcl::data {
namespace {

constexpr const char* kFormat = "dtcl-calib-1";

using nlohmann::json;

// Reads one JSON document; every error names `where` (the file) and the
// key path inside it.
class Reader {
 public:
  explicit Reader(std::string where) : where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    DTCL_FAIL(ErrorKind::kData, where_, key, ": ", what);
  }

  static std::string kind(const json& v) {
    if (v.is_null()) return "null";
    if (v.is_array()) return "an array of " + std::to_string(v.size());
    if (v.is_object()) return "an object";
    if (v.is_string()) return "a string";
    if (v.is_boolean()) return "a boolean";
    return "a number";
  }

  const json& member(const json& obj, const std::string& parent, const std::string& name) const {
    const std::string key = parent.empty() ? name : parent + "." + name;
    if (!obj.contains(name)) fail(key, "missing key");
    return obj.at(name);
  }

  void expect_object(const json& v, const std::string& key) const {
    if (!v.is_object()) fail(key, "expected an object, got " + kind(v));
  }

  double number(const json& v, const std::string& key) const {
    if (!v.is_number()) fail(key, "expected a number, got " + kind(v));
    return v.get<double>();
  }

  int positive_int(const json& v, const std::string& key) const {
    if (!v.is_number_integer() || v.get<int64_t>() <= 0 || v.get<int64_t>() > (1 << 20))
      fail(key, "expected a positive integer (pixels), got " + v.dump());
    return static_cast<int>(v.get<int64_t>());
  }

  template <size_t N>
  std::array<double, N> vec(const json& v, const std::string& key) const {
    if (!v.is_array() || v.size() != N)
      fail(key, "expected an array of " + std::to_string(N) + " numbers, got " + kind(v));
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) out[i] = number(v[i], key + "[" + std::to_string(i) + "]");
    return out;
  }

  template <int R, int C>
  Eigen::Matrix<double, R, C> matrix(const json& v, const std::string& key) const {
    const std::string form = "expected a " + std::to_string(R) + "x" + std::to_string(C) +
                             " array of numbers (" + std::to_string(R) + " rows of " +
                             std::to_string(C) + ")";
    if (!v.is_array() || v.size() != static_cast<size_t>(R)) fail(key, form + ", got " + kind(v));
    Eigen::Matrix<double, R, C> m;
    for (int r = 0; r < R; ++r) {
      const json& row = v[static_cast<size_t>(r)];
      const std::string rk = key + "[" + std::to_string(r) + "]";
      if (!row.is_array() || row.size() != static_cast<size_t>(C))
        fail(rk, form + ", got " + kind(row));
      for (int c = 0; c < C; ++c)
        m(r, c) = number(row[static_cast<size_t>(c)], rk + "[" + std::to_string(c) + "]");
    }
    return m;
  }

  Pose3 pose(const json& v, const std::string& key) const {
    expect_object(v, key);
    const auto q = vec<4>(member(v, key, "rotation"), key + ".rotation");
    const auto t = vec<3>(member(v, key, "translation"), key + ".translation");
    const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if (!(std::abs(n2 - 1.0) < 1e-3))
      fail(key + ".rotation",
           "expected a unit quaternion [w, x, y, z], got norm² " + std::to_string(n2));
    return Pose3::from_wxyz(q, t, where_);
  }

 private:
  std::string where_;
};

json pose_json(const Pose3& p) {
  const Eigen::Quaterniond& q = p.rotation;
  return {{"rotation", {q.w(), q.x(), q.y(), q.z()}},
          {"translation", {p.translation.x(), p.translation.y(), p.translation.z()}}};
}

template <class M>
json matrix_json(const M& m) {
  json rows = json::array();
  for (int r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const std::string& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

FrameInfo frame_from_calib_json(const json& j, const std::string& where,
                                const std::vector<std::string>& image_paths,
                                const std::vector<std::string>& camera_names) {
  const Reader rd(where);
  rd.expect_object(j, "(top level)");
  if (j.contains("format") && j.at("format") != kFormat)
    rd.fail("format", std::string("expected \"") + kFormat + "\", got " + j.at("format").dump());
  FrameInfo f;
  f.token = std::filesystem::path(where).stem().string();
  if (j.contains("token")) {
    if (!j.at("token").is_string())
      rd.fail("token", "expected a string, got " + Reader::kind(j.at("token")));
    f.token = j.at("token").get<std::string>();
  }
  f.scene = f.token;
  f.ego2global = rd.pose(rd.member(j, "", "ego2global"), "ego2global");
  const bool have_lidar2ego = j.contains("lidar2ego");
  if (have_lidar2ego) f.model2ego = rd.pose(j.at("lidar2ego"), "lidar2ego");
  const json& cams = rd.member(j, "", "cameras");
  if (!cams.is_array() || cams.size() != camera_names.size())
    rd.fail("cameras", "expected an array of " + std::to_string(camera_names.size()) +
                           " cameras (data.cameras: " + join(camera_names) + "), got " +
                           Reader::kind(cams));
  DTCL_CHECK(image_paths.size() == camera_names.size(), ErrorKind::kUsage, "--image", "expected ",
             camera_names.size(), " images, one per camera in data.cameras order (",
             join(camera_names), "), got ", image_paths.size());
  if (j.contains("can_bus")) {
    const json& cb = j.at("can_bus");
    if (!cb.is_array() || cb.size() != 18)
      rd.fail("can_bus",
              "expected an array of 18 numbers (MapTR's img_metas can_bus: "
              "translation[3], quaternion w x y z[4], CAN signals[9], patch angle "
              "rad, deg), got " +
                  Reader::kind(cb));
    CanBusVector v{};
    for (size_t i = 0; i < v.size(); ++i)
      v[i] = rd.number(cb[i], "can_bus[" + std::to_string(i) + "]");
    f.can_bus = v;
  }
  const Pose3 global2model = (f.ego2global * f.model2ego).inverse();
  for (size_t i = 0; i < cams.size(); ++i) {
    const std::string key = "cameras[" + std::to_string(i) + "]";
    const json& cj = cams[i];
    rd.expect_object(cj, key);
    CameraInfo c;
    const json& name = rd.member(cj, key, "name");
    if (!name.is_string() || name.get<std::string>() != camera_names[i])
      rd.fail(key + ".name", "expected \"" + camera_names[i] + "\" (data.cameras[" +
                                 std::to_string(i) + "]), got " + name.dump());
    c.name = camera_names[i];
    c.image_path = image_paths[i];
    c.width = rd.positive_int(rd.member(cj, key, "width"), key + ".width");
    c.height = rd.positive_int(rd.member(cj, key, "height"), key + ".height");
    c.intrinsics = rd.matrix<3, 3>(rd.member(cj, key, "intrinsics"), key + ".intrinsics");
    const bool s2e = cj.contains("sensor2ego"), s2l = cj.contains("sensor2lidar");
    if (s2e == s2l)
      rd.fail(key,
              std::string("expected exactly one of \"sensor2ego\" and \"sensor2lidar\", got ") +
                  (s2e ? "both" : "neither"));
    c.ego2global = f.ego2global;
    if (s2e) {
      if (!have_lidar2ego) rd.fail("lidar2ego", "missing key (needed by " + key + ".sensor2ego)");
      c.cam2ego = rd.pose(cj.at("sensor2ego"), key + ".sensor2ego");
      if (cj.contains("ego2global"))
        c.ego2global = rd.pose(cj.at("ego2global"), key + ".ego2global");
      c.cam2model = global2model * c.ego2global * c.cam2ego;
    } else {
      if (cj.contains("ego2global"))
        rd.fail(key + ".ego2global", "only allowed with \"sensor2ego\"");
      c.cam2model = rd.pose(cj.at("sensor2lidar"), key + ".sensor2lidar");
      c.cam2ego = f.model2ego * c.cam2model;
    }
    c.model2img = cj.contains("lidar2img") ? rd.matrix<4, 4>(cj.at("lidar2img"), key + ".lidar2img")
                                           : model2img(c.intrinsics, c.cam2model);
    f.cameras.push_back(std::move(c));
  }
  return f;
}

FrameInfo read_calib_json(const std::string& path, const std::vector<std::string>& image_paths,
                          const std::vector<std::string>& camera_names) {
  std::ifstream in(path);
  DTCL_CHECK(in.good(), ErrorKind::kIo, path, "cannot open the calibration file");
  json j;
  try {
    in >> j;
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number like 1e999
    DTCL_FAIL(ErrorKind::kData, path, "malformed JSON: ", e.what());
  }
  return frame_from_calib_json(j, path, image_paths, camera_names);
}

json calib_json(const FrameInfo& frame) {
  json cams = json::array();
  for (const CameraInfo& c : frame.cameras) {
    cams.push_back({{"name", c.name},
                    {"width", c.width},
                    {"height", c.height},
                    {"intrinsics", matrix_json(c.intrinsics)},
                    {"sensor2ego", pose_json(c.cam2ego)},
                    {"ego2global", pose_json(c.ego2global)}});
  }
  json out = {{"format", kFormat},
              {"token", frame.token},
              {"ego2global", pose_json(frame.ego2global)},
              {"lidar2ego", pose_json(frame.model2ego)},
              {"cameras", cams}};
  if (frame.can_bus) out["can_bus"] = *frame.can_bus;
  return out;
}

void write_calib_json(const std::string& path, const FrameInfo& frame) {
  io::write_file_atomic(path, calib_json(frame).dump(2) + "\n");
}

Sample single_frame_sample(const FrameInfo& frame, int history_frames) {
  Sample s;
  s.current = frame;
  // The same arithmetic as the readers' scene start, so the motion is the
  // one they give (identity up to rounding).
  const Pose3 cur2global = frame.ego2global * frame.model2ego;
  const Pose3 h2c = cur2global.inverse() * cur2global;
  for (int h = 0; h < history_frames; ++h) {
    s.history.push_back(frame);
    s.history2current.push_back(h2c);
    s.history2current_se2.push_back(Pose2::from_pose3(h2c));
    s.history_gt.emplace_back();
  }
  return s;
}

}  // namespace dtcl::data
