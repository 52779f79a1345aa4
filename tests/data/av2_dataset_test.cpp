// A synthetic Argoverse 2 log written with Av2LogWriter (Feather files,
// JPEGs, map JSON) is read back by Av2Dataset and collated into a Batch:
// sampling intervals, camera sync and drops, projections, history motion
// and vector GT.
#include <gtest/gtest.h>

#include <ATen/ATen.h>
#include <filesystem>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/av2/av2_dataset.h"
#include "data/av2/av2_image.h"
#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "data/gt_export.h"
#include "data/loader/collate.h"
#include "synth/av2_log_writer.h"
#include "test_paths.h"

namespace dtcl::data::av2 {
namespace {

constexpr int64_t kT0 = 315966265259836000;
constexpr int kSweeps = 6;
constexpr int kW = 40, kH = 30;  // tiny landscape images; front centre is portrait

// A straight east-west road: the ego drives along +x at 10 m/s.
const char* kMap = R"({
 "lane_segments": {
  "1": {"id": 1, "is_intersection": false, "lane_type": "VEHICLE",
        "left_lane_boundary": [{"x": -50, "y": 1.75, "z": 0}, {"x": 80, "y": 1.75, "z": 0}],
        "right_lane_boundary": [{"x": -50, "y": -1.75, "z": 0}, {"x": 80, "y": -1.75, "z": 0}],
        "left_lane_mark_type": "DOUBLE_SOLID_YELLOW", "right_lane_mark_type": "NONE",
        "left_neighbor_id": null, "right_neighbor_id": 99, "predecessors": [], "successors": [7]}},
 "pedestrian_crossings": {
  "5": {"id": 5, "edge1": [{"x": 10, "y": -6, "z": 0}, {"x": 10, "y": 6, "z": 0}],
        "edge2": [{"x": 13, "y": -6, "z": 0}, {"x": 13, "y": 6, "z": 0}]}},
 "drivable_areas": {
  "3": {"id": 3, "area_boundary": [{"x": -50, "y": -5, "z": 0}, {"x": 80, "y": -5, "z": 0},
                                    {"x": 80, "y": 5, "z": 0}, {"x": -50, "y": 5, "z": 0}]}}
})";

constexpr const char* kLogId = "00000000-synt-h000-0000-000000000001";

// Writes root/sensor/<split>/<id>: 6 sweeps at 10 Hz, 7 cameras at 20 Hz
// with a per-camera stagger; ring_side_left lacks its images near sweep 5.
std::string write_log(const std::string& root, const std::string& split = "train",
                      const std::string& id = kLogId) {
  const std::string dir = root + "/sensor/" + split + "/" + id;
  synth::Av2LogWriter w(dir);
  Calibration calib;
  int c = 0;
  for (const std::string& cam : ring_cameras()) {
    // Camera c looks along ego yaw = c · 360° / 7 (x right, y down, z forward).
    const double yaw = 2.0 * M_PI * c / 7.0;
    Eigen::Matrix3d R;
    R.col(2) = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);   // forward
    R.col(0) = Eigen::Vector3d(std::sin(yaw), -std::cos(yaw), 0);  // right
    R.col(1) = Eigen::Vector3d(0, 0, -1);                          // down
    Pose3 p;
    p.rotation = Eigen::Quaterniond(R);
    p.translation = Eigen::Vector3d(1.0, 0.0, 1.5);
    calib.sensor2ego[cam] = p;
    const bool portrait = cam == "ring_front_center";
    CameraIntrinsics k;
    k.width = portrait ? kH : kW;
    k.height = portrait ? kW : kH;
    k.K << 20.0, 0, k.width / 2.0, 0, 20.0, k.height / 2.0, 0, 0, 1;
    calib.intrinsics[cam] = k;
    ++c;
  }
  calib.sensor2ego["up_lidar"] = Pose3();
  w.write_calibration(calib);

  std::vector<int64_t> stamps;
  std::vector<Pose3> poses;
  const int64_t step = 50'000'000;  // 20 Hz
  for (int k = 0; k < 2 * kSweeps + 2; ++k) {
    for (int cam = 0; cam <= 7; ++cam) {
      // cam 7 = the lidar; camera c fires 2 ms · c after the sweep.
      const int64_t t = kT0 + k * step + (cam < 7 ? 2'000'000LL * cam : 0);
      if (cam == 7 && k % 2 != 0) continue;
      stamps.push_back(t);
      poses.push_back(
          Pose3::from_wxyz({1, 0, 0, 0}, {1e-9 * static_cast<double>(t - kT0) * 10.0, 0, 0.5}));
      if (cam == 7) {
        if (k / 2 < kSweeps) {
          LidarSweep s;
          s.xyz = {5.0f, 0.5f, -1.0f, -3.0f, 2.0f, 0.25f};
          w.write_sweep(t, s);
        }
        continue;
      }
      if (cam == 6 && k >= 9) continue;  // ring_side_left: nothing near sweep 5
      const std::string& name = ring_cameras()[static_cast<size_t>(cam)];
      const CameraIntrinsics& in = calib.intrinsics.at(name);
      std::vector<uint8_t> bgr(static_cast<size_t>(in.width * in.height * 3),
                               static_cast<uint8_t>(30 * cam));
      w.write_image(name, t, bgr, in.width, in.height);
    }
  }
  w.write_poses(stamps, poses);
  w.write_map(kMap, "PIT");
  return dir;
}

DataConfig config(const std::string& root) {
  DataConfig cfg;
  cfg.dataset = DatasetKind::kArgoverse2;
  cfg.root = root;
  cfg.pc_range = {-30, -15, 30, 15};
  cfg.history_frames = 1;
  cfg.bev_h = 10;
  cfg.bev_w = 20;
  cfg.num_workers = 0;
  cfg.photometric_aug = false;
  return cfg;
}

class Av2DatasetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new std::string(test::make_temp_dir("av2_ds"));
    write_log(*root_);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*root_);
    delete root_;
  }
  static std::string* root_;
};
std::string* Av2DatasetTest::root_ = nullptr;

TEST_F(Av2DatasetTest, FactoryBuildsAnAv2Dataset) {
  std::unique_ptr<Dataset> ds = make_dataset(config(*root_), "train");
  ASSERT_NE(dynamic_cast<Av2Dataset*>(ds.get()), nullptr);
  EXPECT_EQ(ds->size(), 5u);  // as the direct construction below
  EXPECT_EQ(ds->range(), (std::vector<double>{-30, -15, 30, 15}));
  Av2Dataset direct(config(*root_), "train");
  EXPECT_EQ(ds->sample(0).gt.size(), direct.sample(0).gt.size());
}

TEST_F(Av2DatasetTest, GtExportAsDtclGtDoes) {
  // What `dtcl gt CONFIG --split train` runs: factory, collect_gt, JSON.
  DataConfig cfg = config(*root_);
  cfg.history_frames = 0;
  std::unique_ptr<Dataset> ds = make_dataset(cfg, "train");
  const std::vector<SampleGt> gts = collect_gt(*ds, 2, nullptr);
  ASSERT_EQ(gts.size(), 5u);
  // Per sample: 1 divider, 1 crossing, 2 boundaries (MapTRv2 rules).
  EXPECT_EQ(count_per_class(gts, 3), (std::vector<int64_t>{5, 5, 10}));
  const std::string json = gt_annotations_json(gts, ds->class_names());
  EXPECT_NE(json.find("ped_crossing"), std::string::npos);
  EXPECT_NE(json.find(gts[0].token), std::string::npos);
}

TEST_F(Av2DatasetTest, TrainUsesEveryFrameAndDropsUnsyncedSweeps) {
  Av2Dataset ds(config(*root_), "train");
  // 6 sweeps, the last lacks ring_side_left within 16.67 ms → 5 samples.
  EXPECT_EQ(ds.num_dropped(), 1);
  ASSERT_EQ(ds.size(), 5u);
  Sample s = ds.sample(1);
  EXPECT_EQ(s.current.token,
            "00000000-synt-h000-0000-000000000001_" + std::to_string(kT0 + 100'000'000));
  EXPECT_EQ(s.current.location, "PIT");
  ASSERT_EQ(s.current.cameras.size(), 7u);
  for (size_t c = 0; c < 7; ++c) {
    const CameraInfo& cam = s.current.cameras[c];
    EXPECT_EQ(cam.name, ring_cameras()[c]);
    EXPECT_TRUE(std::filesystem::exists(cam.image_path)) << cam.image_path;
    // The matched image is the one fired 2 ms · c after the sweep.
    EXPECT_NE(cam.image_path.find(std::to_string(kT0 + 100'000'000 + 2'000'000LL * c)),
              std::string::npos);
  }
  EXPECT_THROW(ds.sample(5), std::out_of_range);
}

TEST_F(Av2DatasetTest, EvalSplitUsesTheValInterval) {
  DataConfig cfg = config(*root_);
  cfg.train_split = "something_else";  // "train" is now an evaluation split
  cfg.av2.val_interval = 2;
  Av2Dataset ds(cfg, "train");
  ASSERT_EQ(ds.size(), 3u);  // frames 0, 2, 4
  Sample s = ds.sample(2);
  EXPECT_EQ(s.current.frame_index, 4);
  // History one step back at the split's interval: frame 2, 2 m behind.
  ASSERT_EQ(s.history.size(), 1u);
  EXPECT_EQ(s.history[0].frame_index, 2);
  EXPECT_NEAR(s.history2current[0].translation.x(), -2.0, 1e-6);
  EXPECT_NEAR(s.history2current_se2[0].theta, 0.0, 1e-12);
}

TEST_F(Av2DatasetTest, ProjectionsGoThroughEachCamerasOwnPose) {
  Av2Dataset ds(config(*root_), "train");
  Sample s = ds.sample(2);
  for (const CameraInfo& cam : s.current.cameras) {
    // model2img · cam2model = K4 (the projection of a camera-frame point).
    Eigen::Matrix4d K4 = Eigen::Matrix4d::Identity();
    K4.topLeftCorner<3, 3>() = cam.intrinsics;
    Eigen::Matrix4d prod = cam.model2img * cam.cam2model.matrix();
    EXPECT_TRUE(prod.isApprox(K4, 1e-9)) << cam.name;
    // The camera fired later than the sweep, so its origin lies ahead of
    // the lidar-time ego by the motion in that time (10 m/s).
    const double ahead = cam.ego2global.translation.x() - s.current.ego2global.translation.x();
    EXPECT_GT(ahead, -1e-12);
    EXPECT_NEAR(cam.cam2model.translation.x(), 1.0 + ahead, 1e-9) << cam.name;
  }
  // Scene start: the history repeats the current frame with no motion.
  Sample first = ds.sample(0);
  EXPECT_EQ(first.history[0].token, first.current.token);
  EXPECT_TRUE(first.history2current[0].matrix().isApprox(Eigen::Matrix4d::Identity()));
}

TEST_F(Av2DatasetTest, VectorGtInTheEgoFrame) {
  Av2Dataset ds(config(*root_), "train");
  Sample s = ds.sample(0);  // ego at x = 0
  int n[3] = {0, 0, 0};
  for (const MapInstance& g : s.gt) ++n[g.label];
  // MapTRv2 rules (default): the right boundary only (a right neighbour is
  // set, no left one; mark types ignored), the crossing, and both long sides
  // of the drivable area cut by the shrunk box.
  EXPECT_EQ(n[0], 1);
  EXPECT_EQ(n[1], 1);
  EXPECT_EQ(n[2], 2);
  for (const MapInstance& g : s.gt) {
    if (g.label == 0) {
      ASSERT_EQ(g.points.size(), 2u);
      EXPECT_NEAR(std::fabs(g.points[0].x), 30.0, 1e-9);
      EXPECT_NEAR(g.points[0].y, -1.75, 1e-9);
    }
    if (g.label == 1) {
      EXPECT_EQ(g.points.size(), 5u);
      EXPECT_EQ(g.points.front(), g.points.back());
    }
  }
  // Two metres later the crossing has moved 2 m towards the ego.
  Sample later = ds.sample(2);
  double min_x0 = 1e9, min_x2 = 1e9;
  for (const MapInstance& g : s.gt)
    if (g.label == 1)
      for (const Point2& p : g.points) min_x0 = std::min(min_x0, p.x);
  for (const MapInstance& g : later.gt)
    if (g.label == 1)
      for (const Point2& p : g.points) min_x2 = std::min(min_x2, p.x);
  EXPECT_NEAR(min_x0, 10.0, 1e-9);
  EXPECT_NEAR(min_x2, 8.0, 1e-9);
  ASSERT_EQ(later.history_gt.size(), 1u);
  EXPECT_EQ(later.history_gt[0].size(), later.gt.size());
  // MapTR main rules: the painted left boundary instead (the right is NONE).
  DataConfig main_cfg = config(*root_);
  main_cfg.av2.gt_rules = "maptr";
  Sample m = Av2Dataset(main_cfg, "train").sample(0);
  int dividers = 0;
  for (const MapInstance& g : m.gt) {
    if (g.label != 0) continue;
    ++dividers;
    ASSERT_EQ(g.points.size(), 2u);
    EXPECT_NEAR(g.points[0].y, 1.75, 1e-9);
  }
  EXPECT_EQ(dividers, 1);
}

TEST_F(Av2DatasetTest, CollatesIntoABatch) {
  DataConfig cfg = config(*root_);
  Av2Dataset ds(cfg, "train");
  std::vector<Sample> samples = {ds.sample(0), ds.sample(3)};
  Batch b = collate(samples, {0, 3}, cfg, /*training=*/false, 0);
  ASSERT_EQ(b.batch_size(), 2);
  // 7 cameras; portrait 15×20 and landscape 20×15 (scale 0.5) share a 32×32 canvas.
  EXPECT_EQ(b.current.images.sizes(), (std::vector<int64_t>{2, 7, 3, 32, 32}));
  EXPECT_EQ(b.current.model2img.sizes(), (std::vector<int64_t>{2, 7, 4, 4}));
  ASSERT_EQ(b.current.targets.labels.size(), 2u);
  EXPECT_EQ(b.current.targets.labels[0].size(0), 4);
  ASSERT_EQ(b.history.size(), 1u);
  EXPECT_EQ(b.history2current.sizes(), (std::vector<int64_t>{2, 1, 4, 4}));
  // Camera c was written with the constant value 30 · c: its normalised
  // pixels differ from camera 0's.
  EXPECT_FALSE(at::allclose(b.current.images[0][0], b.current.images[0][3]));
}

TEST_F(Av2DatasetTest, LidarDepthFromTheFeatherSweep) {
  DataConfig cfg = config(*root_);
  cfg.depth = true;
  Av2Dataset ds(cfg, "train");
  Batch b = collate({ds.sample(0)}, {0}, cfg, /*training=*/false, 0);
  ASSERT_TRUE(b.current.depth.defined());
  ASSERT_EQ(b.current.depth.sizes(), (std::vector<int64_t>{1, 7, 32, 32}));
  // Sweep point (5, 0.5, -1) (ego = model frame) seen by ring_front_center
  // (camera 0, at (1, 0, 1.5) looking along +x, f = 20, portrait 30 × 40):
  // camera (right, down, forward) = (-0.5, 2.5, 4), pixel (15 - 2.5, 20 + 12.5)
  // = (12.5, 32.5), × 0.5 → (6.25, 16.25) → (6, 16), depth 4.
  const at::Tensor d = b.current.depth[0][0];
  EXPECT_FLOAT_EQ(d[16][6].item<float>(), 4.0f);
  EXPECT_EQ(d.ne(0).sum().item<int64_t>(), 1);
  // The other point (-3, 2, 0.25) lies behind camera 0: camera 0 has only
  // the one return; the depth elsewhere is within the configured range.
  const at::Tensor all = b.current.depth;
  EXPECT_GT(all.ne(0).sum().item<int64_t>(), 0);
  EXPECT_TRUE(all.masked_select(all.ne(0)).ge(cfg.depth_min).all().item<bool>());
}

TEST(Av2Image, PaddedSquareCanvas) {
  pipeline::ImageOptions opt;
  opt.scale = 0.3;
  pipeline::ImageGeometry portrait = av2_image_geometry(1550, 2048, opt, 2048);
  pipeline::ImageGeometry landscape = av2_image_geometry(2048, 1550, opt, 2048);
  EXPECT_EQ(portrait.resized_w, 465);
  EXPECT_EQ(portrait.resized_h, 614);
  for (const auto& g : {portrait, landscape}) {
    EXPECT_EQ(g.padded_w, 640);
    EXPECT_EQ(g.padded_h, 640);
    EXPECT_DOUBLE_EQ(g.img_aug(0, 0), 0.3);
  }
  DTCL_EXPECT_THROW_WITH(av2_image_geometry(4096, 10, opt, 2048),
                         "data.av2.image_pad_size: a 4096x10 image does not fit the 2048-pixel "
                         "square");
}

// data.splits_file lists a split's logs by id, wherever they are under the
// root; its "geographic" object is StreamMapNet's location-disjoint form.
TEST(Av2ListedSplits, SplitsFileListsLogsAcrossTheOfficialSplits) {
  const std::string root = test::make_temp_dir("av2_lists");
  const std::string a = kLogId, b = "00000000-synt-h000-0000-000000000002",
                    c = "00000000-synt-h000-0000-000000000003";
  write_log(root, "train", a);
  write_log(root, "train", b);
  write_log(root, "val", c);
  const std::string file = root + "/av2_splits.json";
  io::write_file_atomic(file, "{\"train\": [\"" + a + "\"], \"val\": [\"" + b +
                                  "\"], \"geographic\": {\"train\": [\"" + c + "\", \"" + a +
                                  "\"], \"val\": [\"" + b + "\"]}}");
  DataConfig cfg = config(root);
  EXPECT_EQ(Av2Dataset(cfg, "train").size(), 10u);  // the train directory: logs a and b
  EXPECT_GT(Av2Dataset(cfg, "val").size(), 0u);     // the val directory: log c
  cfg.splits_file = file;
  EXPECT_EQ(split_log_dirs(cfg, "train"), (std::vector<std::string>{root + "/sensor/train/" + a}));
  EXPECT_EQ(split_log_dirs(cfg, "val"), (std::vector<std::string>{root + "/sensor/train/" + b}));
  cfg.split_scheme = SplitScheme::kGeographic;
  // Log c comes from the val directory; the logs are in id order.
  EXPECT_EQ(split_log_dirs(cfg, "train"),
            (std::vector<std::string>{root + "/sensor/train/" + a, root + "/sensor/val/" + c}));
  const Av2Dataset geo(cfg, "train");
  EXPECT_EQ(geo.size(), 10u);  // two logs of 5 training samples each
  EXPECT_EQ(geo.name(), "av2:train:geographic");
  EXPECT_EQ(make_dataset(cfg, "val")->size(), Av2Dataset(config(root), "val").size());

  io::write_file_atomic(file, "{\"geographic\": {\"train\": [\"" + a +
                                  "\", \"missing-log\"], \"val\": [\"" + b + "\", \"" + b +
                                  "\"]}}");
  DTCL_EXPECT_THROW_WITH(split_log_dirs(cfg, "train"),
                         file + ": log 'missing-log' is listed but not under " + root +
                             "/sensor/{train,val,test}/ or " + root + "/{train,val,test}/");
  DTCL_EXPECT_THROW_WITH(split_log_dirs(cfg, "val"),
                         file + ": log '" + b + "' is listed twice in split 'val'");
  std::filesystem::remove_all(root);
}

TEST(Av2DatasetErrors, MissingSplit) {
  DTCL_EXPECT_THROW_WITH(Av2Dataset(config("/nonexistent"), "val"),
                         "/nonexistent: no Argoverse 2 split 'val' (expected "
                         "/nonexistent/sensor/val/<log_id>/)");
}

}  // namespace
}  // namespace dtcl::data::av2
