// Feather v2 reader on the real av2-api test data (values from
// shared/fixtures/README.md and shared/spec/data.md §5.4).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "av2_fixture_paths.h"
#include "core/error.h"
#include "data/av2/feather_table.h"

namespace dtcl::data::feather {
namespace {

std::string av2(const std::string& rel) { return test::av2_test_data_dir() + "/" + rel; }
const std::string kLog = "sensor/val/7fab2350-7eaf-3b7e-a39d-6937a4c1bede/";

TEST(FeatherReader, CalibrationHasElevenSensors) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  FeatherTable t = read_feather(av2(kLog + "calibration/egovehicle_SE3_sensor.feather"));
  EXPECT_EQ(t.num_rows(), 11);
  EXPECT_EQ(t.num_batches(), 1);
  EXPECT_EQ(t.compression(), Compression::kLz4Frame);
  ASSERT_EQ(t.columns().size(), 8u);
  EXPECT_EQ(t.columns()[0].name, "sensor_name");
  EXPECT_EQ(t.columns()[0].type, ColumnType::kUtf8);
  std::vector<std::string> names = t.column<std::string>("sensor_name");
  int ring = 0, stereo = 0, lidar = 0;
  for (const std::string& n : names) {
    ring += n.rfind("ring_", 0) == 0;
    stereo += n.rfind("stereo_", 0) == 0;
    lidar += n == "up_lidar" || n == "down_lidar";
  }
  EXPECT_EQ(ring, 7);
  EXPECT_EQ(stereo, 2);
  EXPECT_EQ(lidar, 2);
  // Every quaternion is a unit quaternion.
  auto qw = t.column<double>("qw"), qx = t.column<double>("qx");
  auto qy = t.column<double>("qy"), qz = t.column<double>("qz");
  for (size_t i = 0; i < 11; ++i) {
    EXPECT_NEAR(qw[i] * qw[i] + qx[i] * qx[i] + qy[i] * qy[i] + qz[i] * qz[i], 1.0, 1e-6);
  }
}

TEST(FeatherReader, IntrinsicsOfRingFrontCenter) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  FeatherTable t = read_feather(av2(kLog + "calibration/intrinsics.feather"));
  ASSERT_EQ(t.num_rows(), 9);
  auto names = t.column<std::string>("sensor_name");
  auto fx = t.column<double>("fx_px"), fy = t.column<double>("fy_px");
  auto cx = t.column<double>("cx_px"), cy = t.column<double>("cy_px");
  auto h = t.column<uint16_t>("height_px");
  auto w = t.column<int32_t>("width_px");  // uint16 widens losslessly
  size_t i = 0;
  while (i < names.size() && names[i] != "ring_front_center") ++i;
  ASSERT_LT(i, names.size());
  EXPECT_NEAR(fx[i], 1776.0415, 1e-4);
  EXPECT_NEAR(fy[i], 1776.0415, 1e-4);
  EXPECT_NEAR(cx[i], 777.9906, 1e-4);
  EXPECT_NEAR(cy[i], 1013.5243, 1e-4);
  EXPECT_EQ(h[i], 2048);
  EXPECT_EQ(w[i], 1550);
}

TEST(FeatherReader, PoseAtLidarTimestamp) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  FeatherTable t = read_feather(av2(kLog + "city_SE3_egovehicle.feather"));
  ASSERT_EQ(t.num_rows(), 2706);
  auto ts = t.column<int64_t>("timestamp_ns");
  size_t i = 0;
  while (i < ts.size() && ts[i] != 315966265259836000) ++i;
  ASSERT_LT(i, ts.size());
  EXPECT_NEAR(t.column<double>("qw")[i], 0.959914, 1e-6);
  EXPECT_NEAR(t.column<double>("qx")[i], -0.007446, 1e-6);
  EXPECT_NEAR(t.column<double>("qy")[i], -0.021523, 1e-6);
  EXPECT_NEAR(t.column<double>("qz")[i], -0.279368, 1e-6);
  EXPECT_NEAR(t.column<double>("tx_m")[i], 5223.814, 1e-3);
  EXPECT_NEAR(t.column<double>("ty_m")[i], 2385.373, 1e-3);
  EXPECT_NEAR(t.column<double>("tz_m")[i], 69.070, 1e-3);
}

TEST(FeatherReader, DummyTwoPointSweepExactly) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  FeatherTable t =
      read_feather(av2("sensor_dataset_logs/dummy/sensors/lidar/315968663259918000.feather"));
  ASSERT_EQ(t.num_rows(), 2);
  EXPECT_EQ(t.get("x").type, ColumnType::kFloat16);
  EXPECT_EQ(t.column<float>("x"), (std::vector<float>{-22.1875f, -20.609375f}));
  EXPECT_EQ(t.column<double>("y"), (std::vector<double>{20.484375, 19.1875}));
  EXPECT_EQ(t.column<uint8_t>("laser_number"), (std::vector<uint8_t>{19, 3}));
  EXPECT_EQ(t.column<int32_t>("offset_ns"), (std::vector<int32_t>{253440, 283392}));
}

TEST(FeatherReader, MultiBatchSweepsOverLinkedLz4Blocks) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  const std::pair<const char*, int64_t> sweeps[] = {{"315966265259836000", 99229},
                                                    {"315966265360032000", 99466}};
  for (const auto& [stamp, rows] : sweeps) {
    FeatherTable t = read_feather(av2(kLog + "sensors/lidar/" + stamp + ".feather"));
    EXPECT_EQ(t.num_rows(), rows);
    EXPECT_EQ(t.num_batches(), 2);
    auto x = t.column<float>("x"), z = t.column<float>("z");
    auto laser = t.column<uint8_t>("laser_number");
    auto offset = t.column<int32_t>("offset_ns");
    ASSERT_EQ(static_cast<int64_t>(x.size()), rows);
    for (size_t i = 0; i < x.size(); ++i) {
      ASSERT_TRUE(std::isfinite(x[i]) && std::fabs(x[i]) < 300.f) << i;
      ASSERT_LT(laser[i], 64) << i;
      ASSERT_TRUE(offset[i] >= 0 && offset[i] < 120'000'000) << i;
    }
  }
}

TEST(FeatherReader, BoolColumnsOfFlowLabels) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  FeatherTable t = read_feather(av2(kLog + "flow_labels.feather"));
  ASSERT_EQ(t.num_rows(), 99229);
  EXPECT_EQ(t.get("dynamic").type, ColumnType::kBool);
  auto dynamic = t.column<bool>("dynamic");
  auto ground = t.column<bool>("is_ground_0");
  size_t n_dyn = 0, n_ground = 0;
  for (size_t i = 0; i < dynamic.size(); ++i) {
    n_dyn += dynamic[i];
    n_ground += ground[i];
  }
  // Both flags occur, neither everywhere: the bits were unpacked, not
  // read as bytes.
  EXPECT_GT(n_dyn, 0u);
  EXPECT_LT(n_dyn, dynamic.size());
  EXPECT_GT(n_ground, 0u);
  EXPECT_LT(n_ground, ground.size());
  EXPECT_EQ(t.get("flow_tx_m").type, ColumnType::kFloat32);
}

TEST(FeatherReader, Utf8ColumnsOfAnnotations) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  FeatherTable t = read_feather(av2(kLog + "annotations.feather"));
  ASSERT_EQ(t.num_rows(), 11364);
  auto uuid = t.column<std::string>("track_uuid");
  auto cat = t.column<std::string>("category");
  for (size_t i = 0; i < uuid.size(); ++i) {
    ASSERT_EQ(uuid[i].size(), 36u) << i;  // canonical UUID text
    ASSERT_FALSE(cat[i].empty()) << i;
  }
  EXPECT_EQ(t.get("num_interior_pts").type, ColumnType::kInt64);
}

TEST(FeatherReader, MissingColumnAndWrongTypeErrors) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  std::string path = av2("sensor_dataset_logs/dummy/sensors/lidar/315968663259918000.feather");
  FeatherTable t = read_feather(path);
  DTCL_EXPECT_THROW_WITH(t.column<double>("w"),
                         path +
                             ": no column 'w' (columns: x, y, z, intensity, laser_number, "
                             "offset_ns)");
  DTCL_EXPECT_THROW_WITH(t.column<int32_t>("x"),
                         path + ": column 'x' is float16, cannot be read as int32");
  DTCL_EXPECT_THROW_WITH(t.column<int8_t>("laser_number"),
                         path + ": column 'laser_number' is uint8, cannot be read as int8");
}

TEST(FeatherReader, NotAFeatherFile) {
  std::string dir = test::make_temp_dir("feather_bad");
  std::string path = dir + "/bad.feather";
  std::ofstream(path) << "this is not an arrow file at all";
  DTCL_EXPECT_THROW_WITH(read_feather(path),
                         path +
                             ": not a Feather v2 / Arrow IPC file (missing ARROW1 magic at "
                             "start or end)");
  DTCL_EXPECT_THROW_WITH(read_feather(dir + "/absent.feather"),
                         dir + "/absent.feather: cannot open the Feather file");
}

TEST(FeatherReader, TruncatedAndCorruptedFilesThrow) {
  const std::string path = av2(kLog + "calibration/intrinsics.feather");
  DTCL_REQUIRE_FIXTURE(path);
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
  // The cuts below keep up to 1000 bytes plus the 10-byte trailer.
  ASSERT_GT(bytes.size(), size_t{1010}) << path << ": too short for the cuts";
  // Keep the trailer, cut the middle: offsets now point outside.
  for (size_t cut : {size_t{100}, size_t{1000}, bytes.size() / 2}) {
    std::vector<uint8_t> b(bytes.begin(), bytes.begin() + static_cast<long>(cut));
    b.insert(b.end(), bytes.end() - 10, bytes.end());
    EXPECT_THROW(parse_feather(b.data(), b.size(), "cut"), Error) << cut;
  }
  // Flip every 7th byte of the body one at a time: never a crash.
  for (size_t i = 8; i + 10 < bytes.size(); i += 7) {
    std::vector<uint8_t> b = bytes;
    b[i] ^= 0x5A;
    try {
      parse_feather(b.data(), b.size(), "flipped");
    } catch (const Error&) {
    }
  }
}

TEST(FeatherHalf, ConversionRoundTrips) {
  EXPECT_EQ(half_to_float(0x3C00), 1.0f);
  EXPECT_EQ(half_to_float(0xC000), -2.0f);
  EXPECT_EQ(half_to_float(0x0001), std::ldexp(1.0f, -24));  // smallest subnormal
  EXPECT_EQ(half_to_float(0x7BFF), 65504.0f);
  EXPECT_TRUE(std::isinf(half_to_float(0x7C00)));
  EXPECT_TRUE(std::isnan(half_to_float(0x7E00)));
  for (uint32_t h = 0; h < 0x7C00; ++h) {
    uint16_t v = static_cast<uint16_t>(h);
    ASSERT_EQ(float_to_half(half_to_float(v)), v) << h;
    ASSERT_EQ(float_to_half(-half_to_float(v)), v | 0x8000) << h;
  }
  // Ties round to even: 1 + 2^-11 lies between 1 and 1 + 2^-10.
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3C00);
  EXPECT_EQ(float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3C02);
  EXPECT_EQ(float_to_half(70000.0f), 0x7C00);
}

}  // namespace
}  // namespace dtcl::data::feather
