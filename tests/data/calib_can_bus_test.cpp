// The calibration JSON's optional "can_bus" (MapTR's 18-value img_metas
// form): parsed verbatim, collated with the first-frame rule ([0:3] and
// [17] are 0 for a frame without a past), written back by calib_json, and
// the error texts of a malformed one.
#include <gtest/gtest.h>

#include <ATen/ATen.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "data/calib/calib_json.h"
#include "data/loader/collate.h"
#include "test_paths.h"

namespace dtcl::data {
namespace {

using nlohmann::json;

const std::vector<std::string> kCams{"CAM_A"};
const std::vector<std::string> kImages{"/img/a.jpg"};

json calib() {
  json pose = {{"rotation", {1.0, 0.0, 0.0, 0.0}}, {"translation", {0.0, 0.0, 0.0}}};
  json cam = {{"name", "CAM_A"},
              {"width", 64},
              {"height", 32},
              {"intrinsics", {{32.0, 0.0, 32.0}, {0.0, 32.0, 16.0}, {0.0, 0.0, 1.0}}},
              {"sensor2ego", pose}};
  return {
      {"ego2global", {{"rotation", {1.0, 0.0, 0.0, 0.0}}, {"translation", {600.0, 1600.0, 0.0}}}},
      {"lidar2ego", pose},
      {"cameras", {cam}}};
}

// A MapTR img_metas can_bus: translation, quaternion, 9 signals, yaw rad, deg.
std::vector<double> maptr_vector() {
  return {600.0,
          1600.0,
          0.0,
          0.5,
          0.5,
          0.5,
          0.5,
          0.25,
          -0.5,
          9.75,
          0.01,
          -0.02,
          0.03,
          4.5,
          0.125,
          0.0,
          1.5707963267948966,
          90.0};
}

FrameInfo parse(const json& j) { return frame_from_calib_json(j, "calib.json", kImages, kCams); }

TEST(CalibCanBus, ParsedVerbatimAndCollatedAsAFirstFrame) {
  json j = calib();
  EXPECT_FALSE(parse(j).can_bus.has_value());
  j["can_bus"] = maptr_vector();
  const FrameInfo f = parse(j);
  ASSERT_TRUE(f.can_bus.has_value());
  for (size_t i = 0; i < 18; ++i) EXPECT_EQ((*f.can_bus)[i], maptr_vector()[i]) << i;

  // Collated as a sample without a past (dtcl infer --calib): the network
  // gets [3:17] of the file, and 0 at the deltas [0:3] and [17], the rule
  // MapTR's forward_test applies to a scene's first frame.
  DataConfig cfg;
  cfg.rasters = false;
  cfg.cameras = kCams;
  FrameInfo g = f;
  g.cameras[0].image_path = test::make_temp_dir("calib_can_bus") + "/a.jpg";
  cv::imwrite(g.cameras[0].image_path, cv::Mat(32, 64, CV_8UC3, cv::Scalar(10, 20, 30)));
  const Batch b = collate({single_frame_sample(g, 1)}, {0}, cfg, /*training=*/false, 0);
  const at::Tensor cb = b.current.can_bus;
  ASSERT_EQ(cb.sizes(), at::IntArrayRef({1, 18}));
  for (int64_t i = 0; i < 18; ++i) {
    const float want =
        i < 3 || i == 17 ? 0.0f : static_cast<float>(maptr_vector()[static_cast<size_t>(i)]);
    EXPECT_EQ(cb[0][i].item<float>(), want) << i;
  }
  EXPECT_TRUE(at::equal(b.history[0].can_bus, cb));
}

TEST(CalibCanBus, WrittenBackWhenKnown) {
  json j = calib();
  EXPECT_FALSE(calib_json(parse(j)).contains("can_bus"));
  j["can_bus"] = maptr_vector();
  const json out = calib_json(parse(j));
  ASSERT_TRUE(out.contains("can_bus"));
  EXPECT_EQ(out.at("can_bus").get<std::vector<double>>(), maptr_vector());
  // And read back to the same vector.
  const FrameInfo back = parse(out);
  ASSERT_TRUE(back.can_bus.has_value());
  for (size_t i = 0; i < 18; ++i) EXPECT_EQ((*back.can_bus)[i], maptr_vector()[i]) << i;
}

TEST(CalibCanBus, ErrorsNameTheKeyAndTheForm) {
  json j = calib();
  j["can_bus"] = std::vector<double>(17, 0.0);
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: can_bus: expected an array of 18 numbers (MapTR's img_metas "
                         "can_bus: translation[3], quaternion w x y z[4], CAN signals[9], patch "
                         "angle rad, deg), got an array of 17");
  j["can_bus"] = "zeros";
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: can_bus: expected an array of 18 numbers (MapTR's img_metas "
                         "can_bus: translation[3], quaternion w x y z[4], CAN signals[9], patch "
                         "angle rad, deg), got a string");
  std::vector<json> v(18, 0.0);
  v[9] = nullptr;
  j["can_bus"] = v;
  DTCL_EXPECT_THROW_WITH(parse(j), "calib.json: can_bus[9]: expected a number, got null");
}

}  // namespace
}  // namespace dtcl::data
