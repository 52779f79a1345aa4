// can_bus[7:16] from the nuScenes CAN-bus expansion, as MapTR's info
// converter (_get_can_bus_info) picks them: the message choice derived by
// hand on the fixture tests/data/can_bus/scene-0061_pose.json, the dataset
// and collation carrying the values to the batch, data.can_bus modes, and
// the error texts of bad pose files.
//
// Fixture: pose messages k = 1..5 at utime 0.7 + 0.2k s (0.9 … 1.7 s), with
// accel = [k.1, k.2, k.3], rotation_rate = [k.4, k.5, k.6], vel = [k.7,
// k.8, k.9]. Test world samples (nuscenes_world_test_util.h) at 1.0, 1.5,
// 2.0 s, ego yaw 0, translation (100 + 5k, 100, 0).
#include <gtest/gtest.h>

#include <ATen/ATen.h>

#include <filesystem>

#include "core/error.h"
#include "data/loader/collate.h"
#include "data/nuscenes/can_bus_expansion.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "nuscenes_world_test_util.h"
#include "test_paths.h"

namespace dtcl::data::nusc {
namespace {

std::string fixture() { return test::source_dir() + "/tests/data/can_bus/scene-0061_pose.json"; }

// The 9 signals of fixture message k (1-based).
CanSignals message(int k) {
  CanSignals s{};
  for (int i = 0; i < 9; ++i) s[static_cast<size_t>(i)] = k + 0.1 * (i + 1);
  return s;
}

void expect_signals(const CanSignals& got, const CanSignals& want) {
  for (size_t i = 0; i < 9; ++i) EXPECT_NEAR(got[i], want[i], 1e-12) << "signal " << i;
}

TEST(CanBusExpansion, MessageChoiceDerivedByHand) {
  const auto msgs = read_can_pose_messages(fixture());
  ASSERT_EQ(msgs.size(), 5u);
  EXPECT_EQ(msgs[0].utime, 900000);
  // 1.0 s: the scan stops at the 1.1 s message (the first later one); the
  // chosen message is the 0.9 s one, but the values come from where the
  // scan stopped: message 2.
  expect_signals(maptr_can_signals(msgs, 1000000), message(2));
  // 1.5 s equals message 4's utime, which does not stop the scan (utime >
  // ts): it stops at message 5.
  expect_signals(maptr_can_signals(msgs, 1500000), message(5));
  // After the last message: the scan runs out, values of the last one.
  expect_signals(maptr_can_signals(msgs, 2000000), message(5));
  // Before the first: the scan stops at once, message 1.
  expect_signals(maptr_can_signals(msgs, 800000), message(1));
}

TEST(CanBusExpansion, SignalsFollowTheChosenMessagesKeyOrder) {
  // The chosen (first) message lists vel, accel, rotation_rate; the values
  // are the scan end's (second message) in that order.
  const auto msgs = parse_can_pose_messages(
      R"([{"utime": 10, "pos": [0, 0, 0], "orientation": [1, 0, 0, 0],
           "vel": [1, 2, 3], "accel": [4, 5, 6], "rotation_rate": [7, 8, 9]},
          {"utime": 30, "accel": [10, 11, 12], "orientation": [1, 0, 0, 0], "pos": [0, 0, 0],
           "rotation_rate": [13, 14, 15], "vel": [16, 17, 18]}])",
      "p.json");
  expect_signals(maptr_can_signals(msgs, 20), {16, 17, 18, 10, 11, 12, 13, 14, 15});
  expect_signals(maptr_can_signals(msgs, 40), {10, 11, 12, 13, 14, 15, 16, 17, 18});
}

TEST(CanBusExpansion, UnavailableScenes) {
  EXPECT_FALSE(can_bus_unavailable("scene-0061"));
  EXPECT_TRUE(can_bus_unavailable("scene-0161"));  // devkit can_blacklist
  EXPECT_TRUE(can_bus_unavailable("scene-0314"));
  EXPECT_FALSE(can_bus_unavailable("scene-0169"));
  EXPECT_TRUE(can_bus_unavailable("my-scene"));  // the devkit asserts scene-NNNN
  EXPECT_EQ(can_pose_path("/d/can_bus", "scene-0001"), "/d/can_bus/scene-0001_pose.json");
}

TEST(CanBusExpansion, BadFilesNameFileMessageKeyAndForm) {
  const std::string ok = R"("utime": 1, "pos": [0, 0, 0], "orientation": [1, 0, 0, 0], )";
  auto parse = [](const std::string& text) { return parse_can_pose_messages(text, "p.json"); };
  DTCL_EXPECT_THROW_WITH(
      parse(R"({"utime": 1})"),
      "p.json: expected a JSON array of pose messages {\"utime\": int, \"pos\": [3], "
      "\"orientation\": [4], \"accel\": [3], \"rotation_rate\": [3], \"vel\": [3]}, got an "
      "object");
  DTCL_EXPECT_THROW_WITH(
      parse("[]"),
      "p.json: no pose messages (expected a JSON array of pose messages {\"utime\": int, "
      "\"pos\": [3], \"orientation\": [4], \"accel\": [3], \"rotation_rate\": [3], \"vel\": "
      "[3]} with at least one message)");
  DTCL_EXPECT_THROW_WITH(parse("[3]"),
                         "p.json: message 0: expected an object {utime, pos, orientation, accel, "
                         "rotation_rate, vel}, got a number");
  const std::string good =
      "{" + ok + R"("accel": [0, 0, 0], "rotation_rate": [0, 0, 0], "vel": [0, 0, 0]})";
  DTCL_EXPECT_THROW_WITH(
      parse("[" + good + ", {" + ok +
            R"("accel": [0, 0], "rotation_rate": [0, 0, 0], "vel": [0, 0, 0]}])"),
      "p.json: message 1, key \"accel\": expected an array of 3 numbers, got 2");
  DTCL_EXPECT_THROW_WITH(
      parse("[{" + ok + R"("accel": [0, "a", 0], "rotation_rate": [0, 0, 0], "vel": [0, 0, 0]}])"),
      "p.json: message 0, key \"accel\": expected an array of 3 numbers, got a string at [1]");
  DTCL_EXPECT_THROW_WITH(parse("[{" + ok + R"("accel": [0, 0, 0], "rotation_rate": [0, 0, 0]}])"),
                         "p.json: message 0, key \"vel\": missing key");
  DTCL_EXPECT_THROW_WITH(
      parse(R"([{"utime": 1.5, "pos": [0, 0, 0]}])"),
      "p.json: message 0, key \"utime\": expected an integer (µs), got a floating-point number");
  DTCL_EXPECT_THROW_WITH(
      parse("[{" + ok +
            R"("accel": [0, 0, 0], "rotation_rate": [0, 0, 0], "vel": [0, 0, 0], "steer": 1}])"),
      "p.json: message 0, key \"steer\": unexpected key (a pose message has exactly utime, pos, "
      "orientation, accel, rotation_rate, vel)");
  DTCL_EXPECT_THROW_WITH(parse(R"([{"utime": 1, "utime": 2}])"),
                         "p.json: message 0, key \"utime\": duplicate key");
  DTCL_EXPECT_THROW_WITH(read_can_pose_messages("/nonexistent/x_pose.json"),
                         "/nonexistent/x_pose.json: cannot read the CAN-bus pose file");
}

struct World {
  std::string root;
  DataConfig cfg;
  explicit World(const std::string& scene = "scene-0061", bool images = false) {
    root = test::make_temp_dir("nusc_can_bus");
    test::NuscWorld w;
    w.scene = scene;
    w.write_images = images;
    w.write(root);
    cfg = w.data_config(root);
    cfg.rasters = false;
  }
  void add_expansion(const std::string& scene = "scene-0061") const {
    std::filesystem::create_directories(root + "/can_bus");
    std::filesystem::copy_file(fixture(), root + "/can_bus/" + scene + "_pose.json");
  }
};

TEST(CanBusExpansion, ChosenMessageLandsInTheBatch) {
  World w("scene-0061", /*images=*/true);
  w.add_expansion();
  NuScenesDataset ds(w.cfg, "train");
  const Sample s0 = ds.sample(0), s1 = ds.sample(1);
  ASSERT_TRUE(s0.current.can_bus.has_value());
  const CanBusVector& v = *s0.current.can_bus;
  // The absolute img_metas form: ego pose, signals of message 2, yaw 0.
  EXPECT_DOUBLE_EQ(v[0], 100.0);
  EXPECT_DOUBLE_EQ(v[1], 100.0);
  EXPECT_DOUBLE_EQ(v[3], 1.0);
  for (size_t i = 0; i < 9; ++i) EXPECT_NEAR(v[7 + i], message(2)[i], 1e-12);
  EXPECT_DOUBLE_EQ(v[16], 0.0);
  ASSERT_TRUE(s1.history[0].can_bus.has_value());  // history frames carry theirs

  // In the batch: [7:16] the signals; [0:3] / [17] deltas to the previous
  // frame (sample 1: 5 m along x, no turn); sample 0 is a scene start.
  const Batch b = collate({s0, s1}, {0, 1}, w.cfg, /*training=*/false, 0);
  const at::Tensor cb = b.current.can_bus;
  ASSERT_EQ(cb.sizes(), at::IntArrayRef({2, 18}));
  for (int64_t i = 0; i < 9; ++i) {
    EXPECT_FLOAT_EQ(cb[0][7 + i].item<float>(),
                    static_cast<float>(message(2)[static_cast<size_t>(i)]));
    EXPECT_FLOAT_EQ(cb[1][7 + i].item<float>(),
                    static_cast<float>(message(5)[static_cast<size_t>(i)]));
  }
  EXPECT_EQ(cb[0][0].item<float>(), 0.0f);
  EXPECT_EQ(cb[1][0].item<float>(), 5.0f);
  EXPECT_EQ(cb[0][3].item<float>(), 1.0f);
  EXPECT_EQ(cb[1][16].item<float>(), 0.0f);
  EXPECT_EQ(cb[1][17].item<float>(), 0.0f);
  // The history frame (sample 0, the start of the scene) has its own.
  ASSERT_EQ(b.history.size(), 1u);
  EXPECT_FLOAT_EQ(b.history[0].can_bus[1][7].item<float>(), 2.1f);
}

TEST(CanBusExpansion, ModesAndScenesWithoutData) {
  World w;
  // auto without the folder: zeros (no vector carried), as before.
  EXPECT_FALSE(NuScenesDataset(w.cfg, "train").sample(0).current.can_bus.has_value());
  DataConfig req = w.cfg;
  req.can_bus = CanBusSource::kRequired;
  DTCL_EXPECT_THROW_WITH(NuScenesDataset(req, "train"),
                         w.root +
                             "/can_bus: CAN-bus expansion folder not found (data.can_bus: "
                             "required; unpack the expansion's can_bus.zip there or set "
                             "data.can_bus_dir)");
  w.add_expansion();
  DataConfig none = w.cfg;
  none.can_bus = CanBusSource::kNone;
  EXPECT_FALSE(NuScenesDataset(none, "train").sample(0).current.can_bus.has_value());
  // data.can_bus_dir points elsewhere (MapTR's layout: beside the root).
  DataConfig moved = w.cfg;
  std::filesystem::rename(
      w.root + "/can_bus",
      w.root + "/../" + std::filesystem::path(w.root).filename().string() + "_can_bus");
  moved.can_bus_dir =
      w.root + "/../" + std::filesystem::path(w.root).filename().string() + "_can_bus";
  moved.can_bus = CanBusSource::kRequired;
  const Sample s = NuScenesDataset(moved, "train").sample(0);
  ASSERT_TRUE(s.current.can_bus.has_value());
  EXPECT_NEAR((*s.current.can_bus)[7], 2.1, 1e-12);

  // A blacklisted scene gets zeros even with a pose file, as MapTR.
  World bl("scene-0161");
  bl.add_expansion("scene-0161");
  const Sample z = NuScenesDataset(bl.cfg, "train").sample(0);
  ASSERT_TRUE(z.current.can_bus.has_value());
  for (size_t i = 7; i < 16; ++i) EXPECT_EQ((*z.current.can_bus)[i], 0.0);

  // A bad pose file fails at construction, naming it.
  World bad;
  std::filesystem::create_directories(bad.root + "/can_bus");
  io::write_file_atomic(bad.root + "/can_bus/scene-0061_pose.json", "[{\"utime\": \"x\"}]");
  DTCL_EXPECT_THROW_WITH(NuScenesDataset(bad.cfg, "train"),
                         bad.root +
                             "/can_bus/scene-0061_pose.json: message 0, key \"utime\": "
                             "expected an integer (µs), got a string");
}

}  // namespace
}  // namespace dtcl::data::nusc
