// NuScenesDataset on the test world (nuscenes_world_test_util.h): split,
// chains, history motion, per-camera projections, map GT, bad samples.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "nuscenes_world_test_util.h"
#include "test_paths.h"

namespace dtcl::data::nusc {
namespace {

struct World {
  std::string root;
  DataConfig cfg;
  explicit World(int frames = 3) {
    root = test::make_temp_dir("nusc_ds");
    test::NuscWorld w;
    w.frames = frames;
    w.write_images = false;
    w.write(root);
    cfg = w.data_config(root);
  }
};

TEST(NuscenesDataset, SamplesHistoryAndMotion) {
  World w;
  NuScenesDataset ds(w.cfg, "train");
  ASSERT_EQ(ds.size(), 3u);
  EXPECT_EQ(ds.name(), "nuscenes:v1.0-mini:train");
  Sample s0 = ds.sample(0);
  EXPECT_EQ(s0.current.token, "sample0000");
  EXPECT_EQ(s0.current.scene, "scene-0061");
  EXPECT_EQ(s0.current.location, "test-town");
  ASSERT_EQ(s0.current.cameras.size(), 6u);
  EXPECT_EQ(s0.current.cameras[1].name, "CAM_FRONT_RIGHT");
  // Scene start: the current frame repeated with zero motion.
  ASSERT_EQ(s0.history.size(), 1u);
  EXPECT_EQ(s0.history[0].token, "sample0000");
  EXPECT_NEAR(s0.history2current[0].translation.norm(), 0.0, 1e-12);
  Sample s2 = ds.sample(2);
  EXPECT_EQ(s2.current.frame_index, 2);
  EXPECT_EQ(s2.history[0].token, "sample0001");
  // The ego moved 5 m along +x = lidar +y: the previous lidar origin lies
  // 5 m behind, (0, -5) in the current lidar frame.
  EXPECT_NEAR(s2.history2current[0].translation.x(), 0.0, 1e-9);
  EXPECT_NEAR(s2.history2current[0].translation.y(), -5.0, 1e-9);
  EXPECT_NEAR(s2.history2current_se2[0].theta, 0.0, 1e-12);
  EXPECT_NEAR(s2.history2current_se2[0].translation.y(), -5.0, 1e-9);
  ASSERT_EQ(s2.history_gt.size(), 1u);
  EXPECT_EQ(s2.history_gt[0].size(), 1u);
  DataConfig no_hist = w.cfg;
  no_hist.history_frames = 0;
  EXPECT_TRUE(NuScenesDataset(no_hist, "train").sample(1).history.empty());
  EXPECT_THROW(ds.sample(3), std::out_of_range);
}

TEST(NuscenesDataset, DividerInTheLidarFrame) {
  World w;
  NuScenesDataset ds(w.cfg, "val");
  Sample s = ds.sample(0);
  // Divider along global y = 102, 2 m left of the lidar at (101, 100):
  // lidar x = -2 (x points right), y from -30 to 30 (forward = +x global).
  ASSERT_EQ(s.gt.size(), 1u);
  EXPECT_EQ(s.gt[0].label, 0);
  ASSERT_EQ(s.gt[0].points.size(), 2u);
  EXPECT_NEAR(s.gt[0].points[0].x, -2.0, 1e-6);
  EXPECT_NEAR(s.gt[0].points[0].y, -30.0, 1e-6);
  EXPECT_NEAR(s.gt[0].points[1].x, -2.0, 1e-6);
  EXPECT_NEAR(s.gt[0].points[1].y, 30.0, 1e-6);
}

TEST(NuscenesDataset, ProjectionUsesEachCamerasOwnEgoPose) {
  World w;
  NuScenesDataset ds(w.cfg, "train");
  Sample s = ds.sample(0);
  // Lidar point (0, 10.5, -0.3) = ego (11.5, 0, 1.5): 10 m in front of the
  // cameras on their optical axis → principal point (80, 45), depth 10.
  const Eigen::Vector4d p(0.0, 10.5, -0.3, 1.0);
  const Eigen::Vector4d front = s.current.cameras[0].model2img * p;
  EXPECT_NEAR(front[2], 10.0, 1e-9);
  EXPECT_NEAR(front[0] / front[2], 80.0, 1e-9);
  EXPECT_NEAR(front[1] / front[2], 45.0, 1e-9);
  // CAM_BACK's ego pose is 0.5 m further ahead → depth 9.5.
  const Eigen::Vector4d back = s.current.cameras[3].model2img * p;
  EXPECT_NEAR(back[2], 9.5, 1e-9);
  EXPECT_NEAR(back[0] / back[2], 80.0, 1e-9);
  EXPECT_EQ(s.current.cameras[0].width, 160);
  EXPECT_DOUBLE_EQ(s.current.cameras[0].intrinsics(0, 0), 80.0);
  EXPECT_NEAR(s.current.model2ego.translation.z(), 1.8, 1e-12);
  EXPECT_EQ(s.current.lidar_path, w.root + "/samples/LIDAR_TOP/lidar0000.pcd.bin");
}

TEST(NuscenesDataset, BadSamplesFailOrAreSkipped) {
  World w;
  DataConfig cfg = w.cfg;
  cfg.cameras = {"CAM_FRONT", "CAM_NOPE"};
  NuScenesDataset strict(cfg, "train");
  DTCL_EXPECT_THROW_WITH(strict.sample(0), "sample0000: sample has no CAM_NOPE key frame");
  cfg.skip_bad_samples = true;
  NuScenesDataset lenient(cfg, "train");
  EXPECT_EQ(lenient.size(), 0u);
  EXPECT_EQ(lenient.skipped(), 3u);
  // Missing images are skipped too when asked (the world has none).
  DataConfig imgs = w.cfg;
  imgs.skip_bad_samples = true;
  EXPECT_EQ(NuScenesDataset(imgs, "train").size(), 0u);

  std::filesystem::remove(w.root + "/maps/expansion/test-town.json");
  NuScenesDataset no_map(w.cfg, "train");
  DTCL_EXPECT_THROW_WITH(no_map.sample(0),
                         w.root + "/maps/expansion/test-town.json: map expansion file not found");
  DTCL_EXPECT_THROW_WITH(NuScenesDataset(w.cfg, "nope"),
                         w.root + "/splits.json: no split named 'nope'");
}

TEST(NuscenesDataset, OfficialSplitsAndFactory) {
  EXPECT_EQ(split_scenes("", "train", "v1.0-trainval").size(), 700u);
  EXPECT_EQ(split_scenes("", "val", "v1.0-trainval").size(), 150u);
  EXPECT_EQ(split_scenes("", "test", "v1.0-test").size(), 150u);
  const auto mini = split_scenes("", "val", "v1.0-mini");
  EXPECT_EQ(mini, (std::vector<std::string>{"scene-0103", "scene-0916"}));
  EXPECT_EQ(split_scenes("", "mini_train", "v1.0-mini").front(), "scene-0061");
  World w;
  auto ds = make_dataset(w.cfg, "train");
  EXPECT_EQ(ds->size(), 3u);
  EXPECT_EQ(ds->class_names().size(), 3u);
}

}  // namespace
}  // namespace dtcl::data::nusc
