// `dtcl inspect` output: the schema / first-rows summary and the JSON dump.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "data/av2/feather_inspect.h"
#include "synth/feather_writer.h"

namespace dtcl::data::feather {
namespace {

FeatherTable small_table() {
  synth::FeatherWriter w;
  w.add("timestamp_ns", std::vector<int64_t>{315966265259836000, 315966265360032000});
  w.add_float16("x", {-22.1875f, -20.609375f});
  w.add_strings("sensor_name", {"ring_front_center", "up_lidar"});
  w.add_bools("dynamic", {true, false});
  std::vector<uint8_t> bytes = w.encode(Compression::kLz4Frame);
  return parse_feather(bytes.data(), bytes.size(), "t.feather");
}

TEST(FeatherInspect, Summary) {
  std::ostringstream os;
  print_feather_summary(small_table(), "t.feather", 1, os);
  EXPECT_EQ(os.str(),
            "t.feather\n"
            "  rows 2, record batches 1, compression lz4_frame\n"
            "  schema (4 columns):\n"
            "    timestamp_ns  int64\n"
            "    x             float16\n"
            "    sensor_name   utf8\n"
            "    dynamic       bool\n"
            "  first 1 rows:\n"
            "          timestamp_ns         x        sensor_name  dynamic\n"
            "    315966265259836000  -22.1875  ring_front_center     true\n");
}

TEST(FeatherInspect, JsonHasEveryValue) {
  std::ostringstream os;
  print_feather_json(small_table(), "t.feather", os);
  nlohmann::json j = nlohmann::json::parse(os.str());
  EXPECT_EQ(j["num_rows"], 2);
  EXPECT_EQ(j["compression"], "lz4_frame");
  EXPECT_EQ(j["schema"][1]["type"], "float16");
  EXPECT_EQ(j["columns"]["timestamp_ns"][1].get<int64_t>(), 315966265360032000);
  EXPECT_EQ(j["columns"]["x"][1].get<double>(), -20.609375);
  EXPECT_EQ(j["columns"]["sensor_name"][0], "ring_front_center");
  EXPECT_EQ(j["columns"]["dynamic"][0], true);
  EXPECT_EQ(j["columns"]["dynamic"][1], false);
}

}  // namespace
}  // namespace dtcl::data::feather
