// A generated synthetic dataset read back through the nuScenes reader:
// tables, chains, blobs, splits, config.yaml, GT that matches the
// generator's geometry, and markings where the reader's model2img projects
// them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "data/nuscenes/nuscenes_db.h"
#include "synth/ground_paint.h"
#include "synth/road_network.h"
#include "synth/synth_dataset.h"
#include "synth_test_options.h"
#include "test_paths.h"

namespace dtcl::synth {
namespace {

using namespace dtcl::data;  // the readers the synthetic world is checked with

namespace fs = std::filesystem;

constexpr int kScenes = 5;
constexpr int kFrames = 2;
constexpr uint64_t kSeed = 13;

// One dataset shared by the tests of this file (2 threads).
const std::string& dataset_root() {
  static const std::string root = [] {
    SynthOptions o = test::synth_test_options("synth_ds", kScenes, kFrames, kSeed);
    o.preview = true;
    const SynthStats st = generate_dataset(o);
    EXPECT_EQ(st.images, kScenes * kFrames * 6);
    EXPECT_EQ(st.sweeps, kScenes * kFrames);
    EXPECT_FALSE(st.preview_path.empty());
    return fs::absolute(o.out).lexically_normal().string();
  }();
  return root;
}

DataConfig config_for(const std::string& root) {
  DataConfig cfg;
  cfg.root = root;
  cfg.version = "v1.0-mini";
  cfg.splits_file = root + "/splits.json";
  return cfg;
}

TEST(SynthDataset, AllThirteenTablesAndTheMapAreWritten) {
  const std::string root = dataset_root();
  for (const char* t :
       {"attribute", "calibrated_sensor", "category", "ego_pose", "instance", "log", "map",
        "sample", "sample_annotation", "sample_data", "scene", "sensor", "visibility"}) {
    EXPECT_TRUE(fs::exists(root + "/v1.0-mini/" + t + ".json")) << t;
  }
  EXPECT_TRUE(fs::exists(root + "/maps/expansion/synth-town.json"));
  const auto map_rows = nlohmann::json::parse(io::read_file(root + "/v1.0-mini/map.json"));
  ASSERT_EQ(map_rows.size(), 1u);
  EXPECT_TRUE(fs::exists(root + "/" + map_rows[0]["filename"].get<std::string>()));
  EXPECT_EQ(map_rows[0]["log_tokens"].size(), static_cast<size_t>(kScenes));
  const auto ann = nlohmann::json::parse(io::read_file(root + "/v1.0-mini/sample_annotation.json"));
  const auto inst = nlohmann::json::parse(io::read_file(root + "/v1.0-mini/instance.json"));
  EXPECT_GT(ann.size(), 0u);
  size_t total = 0;
  for (const auto& i : inst) total += i["nbr_annotations"].get<size_t>();
  EXPECT_EQ(total, ann.size());
}

TEST(SynthDataset, ReaderLoadsScenesChainsAndBlobs) {
  const std::string root = dataset_root();
  const auto db = nusc::NuScenesDb::load(root, "v1.0-mini");
  ASSERT_EQ(db.scenes().size(), static_cast<size_t>(kScenes));
  EXPECT_EQ(db.samples().size(), static_cast<size_t>(kScenes * kFrames));
  EXPECT_EQ(db.sample_data().size(), static_cast<size_t>(kScenes * kFrames * 7));
  for (const auto& sc : db.scenes()) {
    EXPECT_EQ(db.location_of(sc), "synth-town");
    const auto chain = db.scene_samples(sc);
    ASSERT_EQ(chain.size(), static_cast<size_t>(kFrames));
    EXPECT_EQ(sc.nbr_samples, kFrames);
    int64_t prev_ts = 0;
    for (uint32_t s : chain) {
      const auto& row = db.samples()[s];
      EXPECT_EQ(row.timestamp - prev_ts, prev_ts == 0 ? row.timestamp : 500000);  // 2 Hz
      prev_ts = row.timestamp;
      for (const char* ch : {"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT", "CAM_BACK",
                             "CAM_BACK_LEFT", "CAM_BACK_RIGHT", "LIDAR_TOP"}) {
        const uint32_t sd = db.sample_data_of(s, ch);
        ASSERT_NE(sd, nusc::kNone) << ch;
        const auto& d = db.sample_data()[sd];
        EXPECT_EQ(db.channel_of(sd), ch);
        const std::string path = db.path_of(sd);
        EXPECT_EQ(path, root + "/" + std::string(d.filename));
        ASSERT_TRUE(fs::exists(path)) << path;
        if (std::string(ch) == "LIDAR_TOP") {
          EXPECT_EQ(d.timestamp, row.timestamp);
          EXPECT_EQ(fs::file_size(path) % 20, 0u);
          EXPECT_GT(fs::file_size(path), 20u * 3000);
        } else {
          const cv::Mat img = cv::imread(path);
          EXPECT_EQ(img.cols, 384);
          EXPECT_EQ(img.rows, 216);
          EXPECT_EQ(d.width, 384);
          EXPECT_GT(d.timestamp, row.timestamp);  // cameras fire after the lidar starts
        }
      }
    }
  }
}

TEST(SynthDataset, SplitsAndConfigFile) {
  const std::string root = dataset_root();
  const auto splits = nlohmann::json::parse(io::read_file(root + "/splits.json"));
  EXPECT_EQ(splits["val"], nlohmann::json::array({"scene-0005"}));
  EXPECT_EQ(splits["train"],
            nlohmann::json::array({"scene-0001", "scene-0002", "scene-0003", "scene-0004"}));
  EXPECT_EQ(splits["mini_val"], splits["val"]);
  EXPECT_EQ(io::read_file(root + "/config.yaml"),
            "# Written by dtcl synth (seed 13, 5 scenes, size tiny).\n"
            "_base_: " +
                test::tiny_synth_base_config() +
                "\n"
                "data:\n"
                "  root: " +
                root +
                "\n"
                "  version: v1.0-mini\n"
                "  splits_file: " +
                root +
                "/splits.json\n"
                "  train_split: train\n"
                "  val_split: val\n");
  EXPECT_EQ(val_scene_indices(1), std::vector<int>({0}));
  EXPECT_EQ(val_scene_indices(3), std::vector<int>({2}));
  EXPECT_EQ(val_scene_indices(11), std::vector<int>({4, 9}));
}

// The reader's samples: every class present, and painted markings where the
// reader's model2img projects the generator's paint points.
TEST(SynthDataset, ReaderSamplesHaveGtAndMarkingsProjectOntoPaint) {
  const std::string root = dataset_root();
  nusc::NuScenesDataset train(config_for(root), "train");
  ASSERT_EQ(train.size(), static_cast<size_t>(4 * kFrames));
  const World world = build_world(kSeed, world_nodes_for(kScenes));
  int with_all = 0, tested = 0, brighter = 0;
  for (size_t i = 0; i < train.size(); ++i) {
    const Sample s = train.sample(i);
    bool has[3] = {false, false, false};
    for (const auto& g : s.gt) has[g.label] = true;
    with_all += has[0] && has[1] && has[2];
    ASSERT_EQ(s.current.cameras.size(), 6u);
    const Pose3 model2global = s.current.ego2global * s.current.model2ego;
    const Eigen::Vector3d c = model2global.translation;
    const GroundPaint paint(world, c.x() - 20, c.y() - 20, c.x() + 20, c.y() + 20);
    const Pose3 global2model = model2global.inverse();
    for (const auto& cam : s.current.cameras) {
      const cv::Mat img = cv::imread(cam.image_path);
      ASSERT_FALSE(img.empty()) << cam.image_path;
      for (const Vec2& m : paint_sample_points(world, 1.0)) {
        if ((m - Vec2(c.x(), c.y())).norm() > 12.0) continue;
        const Material mat = paint.material(m.x(), m.y());
        if (mat != Material::kWhitePaint && mat != Material::kYellowPaint) continue;
        // The ground point (z = 0 in the global frame) in the model frame.
        const Eigen::Vector3d pm = global2model * Eigen::Vector3d(m.x(), m.y(), 0.0);
        const Eigen::Vector4d uvw = cam.model2img * Eigen::Vector4d(pm.x(), pm.y(), pm.z(), 1.0);
        if (uvw.z() < 3.0) continue;
        const int u = static_cast<int>(std::lround(uvw.x() / uvw.z()));
        const int v = static_cast<int>(std::lround(uvw.y() / uvw.z()));
        if (u < 0 || v < 0 || u >= img.cols || v >= img.rows) continue;
        const cv::Vec3b px = img.at<cv::Vec3b>(v, u);
        // Paint is bright (white) or yellow: red channel well above asphalt's ~90.
        ++tested;
        brighter += px[2] > 140;
      }
    }
  }
  EXPECT_GE(with_all, static_cast<int>(train.size()) * 6 / 10);
  ASSERT_GT(tested, 30);
  // Vehicles hide some marks from some cameras; most must be visible paint.
  EXPECT_GE(brighter, tested * 3 / 4) << brighter << " of " << tested;
}

TEST(SynthDataset, SameFilesForAnyThreadCount) {
  SynthOptions o;
  o.scenes = 1;
  o.frames = 2;
  o.seed = 3;
  o.out = test::make_temp_dir("synth_t1");
  o.threads = 1;
  generate_dataset(o);
  const std::string a = o.out;
  o.out = test::make_temp_dir("synth_t2");
  o.threads = 2;
  generate_dataset(o);
  const std::string b = o.out;
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), a).string();
    EXPECT_EQ(io::read_file(e.path().string()), io::read_file(b + "/" + rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 13 + 1 + 1 + 14 + 1);         // tables, map, prior raster, blobs, splits
  EXPECT_FALSE(fs::exists(a + "/config.yaml"));  // no base config given
}

TEST(SynthDataset, BadOptionsAreUsageErrors) {
  SynthOptions o;
  DTCL_EXPECT_THROW_WITH(generate_dataset(o), "--out: an output directory is required");
  o.out = test::make_temp_dir("synth_bad");
  o.scenes = 0;
  DTCL_EXPECT_THROW_WITH(generate_dataset(o), "--scenes: must be >= 1, got 0");
  o.scenes = 1;
  o.frames = 1;
  DTCL_EXPECT_THROW_WITH(generate_dataset(o), "--frames: must be >= 2, got 1");
}

}  // namespace
}  // namespace dtcl::synth
