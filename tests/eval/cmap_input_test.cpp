// C-mAP's file side: scene / pose / track-id keys in the MapTR-format files
// (read, written, optional), the pairing with its errors, and the turn of
// our LiDAR-frame coordinates onto MapTracker's canvas axes.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "eval/consistency/cmap.h"
#include "eval/consistency/cmap_input.h"
#include "eval/map_json.h"
#include "test_paths.h"

namespace dtcl::eval {
namespace {

const std::vector<std::string> kClasses{"divider", "ped_crossing", "boundary"};

SequenceFrame seq(const std::string& scene, double yaw, double x, double y) {
  SequenceFrame f;
  f.scene = scene;
  const double c = std::cos(yaw), s = std::sin(yaw);
  f.pose.rotation = {c, -s, 0, s, c, 0, 0, 0, 1};
  f.pose.translation = {x, y, 1.5};
  return f;
}

// A 3-frame scene in our LiDAR frame (x right, y forward): the ego drives
// 4 m forward per frame along its heading (yaw 0.3); a static divider 2 m to
// the right; predictions on it with identities 5, 5, 6 (a switch at frame 2).
void make_files(GtFile& gt, ResultsFile& res, bool with_ids) {
  const double yaw = 0.3;
  for (int i = 0; i < 3; ++i) {
    const std::string tok = "t" + std::to_string(i);
    // The ego's forward axis is the model frame's +y; in global it points
    // along yaw + 90 degrees for a model frame turned like the LiDAR's.
    const double fx = -std::sin(yaw) * 4.0 * i, fy = std::cos(yaw) * 4.0 * i;
    gt.tokens.push_back(tok);
    gt.sequence.frames.push_back(seq("scene-1", yaw, fx, fy));
    const double y0 = -20.0 - 4.0 * i, y1 = 25.0 - 4.0 * i;
    gt.vectors.push_back({{0, {{2.0, y0}, {2.0, y1}}}});
    res.tokens.push_back(tok);
    res.vectors.push_back({{0, 0.9, {{2.1, y0}, {2.1, y1}}}});
    if (with_ids) res.track_ids.push_back({i < 2 ? 5 : 6});
  }
}

TEST(MapJsonSequence, RoundTripsScenePoseAndTrackIds) {
  GtFile gt;
  ResultsFile res;
  make_files(gt, res, true);
  const std::string dir = test::make_temp_dir("cmap_json");
  write_gt_file(dir + "/gt.json", gt, kClasses);
  write_results_file(dir + "/res.json", res, kClasses);
  const GtFile g2 = read_gt_file(dir + "/gt.json", kClasses);
  const ResultsFile r2 = read_results_file(dir + "/res.json", kClasses);
  ASSERT_TRUE(g2.sequence.present());
  ASSERT_EQ(g2.sequence.frames.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(g2.sequence.frames[i].scene, "scene-1");
    EXPECT_EQ(g2.sequence.frames[i].pose.rotation, gt.sequence.frames[i].pose.rotation);
    EXPECT_EQ(g2.sequence.frames[i].pose.translation, gt.sequence.frames[i].pose.translation);
  }
  EXPECT_FALSE(r2.sequence.present());
  EXPECT_EQ(r2.track_ids, res.track_ids);
}

TEST(MapJsonSequence, OldFilesStillReadAndConsistencyNamesTheMissingKey) {
  const std::string dir = test::make_temp_dir("cmap_old");
  io::write_file_atomic(dir + "/gt.json",
                        R"({"GTs": [{"sample_token": "a", "vectors": [{"pts": [[0, 0], [1, 0]], )"
                        R"("type": 0}]}]})");
  io::write_file_atomic(dir + "/res.json",
                        R"({"results": [{"sample_token": "a", "vectors": [{"pts": [[0, 0], )"
                        R"([1, 0]], "type": 0, "confidence_level": 0.5}]}]})");
  GtFile gt = read_gt_file(dir + "/gt.json", kClasses);
  ResultsFile res = read_results_file(dir + "/res.json", kClasses);
  EXPECT_FALSE(gt.sequence.present());
  EXPECT_TRUE(res.track_ids.empty());
  EXPECT_EQ(pair_by_token(gt, res).size(), 1u);  // mAP still works
  DTCL_EXPECT_THROW_WITH(
      pair_for_cmap(gt, res, dir + "/gt.json", dir + "/res.json"),
      dir +
          "/gt.json: C-mAP needs every sample's \"scene_token\" and \"model2global\" (scene "
          "order and pose) in the GT or the results file; sample a has no \"scene_token\" (and "
          "neither has " +
          dir + "/res.json); write them with this version's `dtcl gt` / `dtcl infer`");
}

TEST(MapJsonSequence, BadPoseIsNamed) {
  const std::string dir = test::make_temp_dir("cmap_bad");
  io::write_file_atomic(
      dir + "/gt.json",
      R"({"GTs": [{"sample_token": "a", "scene_token": "s", "model2global": )"
      R"({"rotation": [[1, 0], [0, 1]], "translation": [0, 0, 0]}, "vectors": []}]})");
  DTCL_EXPECT_THROW_WITH(read_gt_file(dir + "/gt.json", kClasses),
                         dir +
                             "/gt.json: sample a \"model2global\".rotation must be 3 rows of 3 "
                             "numbers");
  io::write_file_atomic(
      dir + "/gt2.json",
      R"({"GTs": [{"sample_token": "a", "scene_token": "s", "model2global": )"
      R"({"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "translation": [0, 0, 0]}, )"
      R"("vectors": []}, {"sample_token": "b", "vectors": []}]})");
  DTCL_EXPECT_THROW_WITH(read_gt_file(dir + "/gt2.json", kClasses),
                         dir + "/gt2.json: sample b has no string \"scene_token\"");
}

TEST(CmapInput, PairsAndTakesTheResultsPosesWhenTheGtHasNone) {
  GtFile gt;
  ResultsFile res;
  make_files(gt, res, true);
  res.sequence = gt.sequence;
  gt.sequence = {};
  const auto s = pair_for_cmap(gt, res, "gt.json", "res.json");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[2].frame.scene, "scene-1");
  EXPECT_EQ(s[2].pred_track_ids, (std::vector<int64_t>{6}));
  // Disagreeing poses are refused, naming the results file.
  GtFile gt2;
  ResultsFile res2;
  make_files(gt2, res2, false);
  res2.sequence = gt2.sequence;
  res2.sequence.frames[1].pose.translation[0] += 0.5;
  DTCL_EXPECT_THROW_WITH(pair_for_cmap(gt2, res2, "gt.json", "res.json"),
                         "res.json: sample t1: the scene or pose differs from the GT file's "
                         "(gt.json)");
}

TEST(CmapInput, LidarFrameIsTurnedOntoMapTrackersCanvas) {
  GtFile gt;
  ResultsFile res;
  make_files(gt, res, true);
  auto s = pair_for_cmap(gt, res, "gt.json", "res.json");
  CmapOptions opt;
  opt.num_threads = 1;
  opt.grid = cmap_layout({-15, -30, 15, 30}, s);
  EXPECT_EQ(opt.grid.width, 200);
  EXPECT_EQ(opt.grid.height, 100);
  EXPECT_EQ(opt.grid.origin_x, -30.0);
  EXPECT_EQ(opt.grid.origin_y, -15.0);
  // (2, y) in x-right / y-forward is (y, -2) in x-forward / y-left.
  EXPECT_EQ(s[0].gts[0].points[0].x, -20.0);
  EXPECT_EQ(s[0].gts[0].points[0].y, -2.0);
  // The turned pose still maps the point to the same global position.
  const auto& r0 = gt.sequence.frames[0].pose.rotation;
  const auto& r1 = s[0].frame.pose.rotation;
  EXPECT_DOUBLE_EQ(r0[0] * 2.0 + r0[1] * -20.0, r1[0] * -20.0 + r1[1] * -2.0);
  EXPECT_DOUBLE_EQ(r0[3] * 2.0 + r0[4] * -20.0, r1[3] * -20.0 + r1[4] * -2.0);
  // The static divider is one GT track across the moving frames (the poses
  // warp it onto itself), the predictions two tracks (identities 5, 6),
  // and frame 2's TP on the GT track owned by track 5 is an FP: TP TP FP
  // of 3 GT -> AP = 1/3 + 1/3.
  const CmapResult r = evaluate_cmap(s, opt);
  EXPECT_EQ(r.num_gt_tracks[0], 1);
  EXPECT_EQ(r.num_pred_tracks[0], 2);
  EXPECT_NEAR(r.ap[0][0], 2.0 / 3.0, 1e-12);
  EXPECT_EQ(r.inconsistent[0][0], 1);
  // A range already 60 x 30 is not turned.
  auto s2 = pair_for_cmap(gt, res, "gt.json", "res.json");
  const RasterGrid g2 = cmap_layout({-30, -15, 30, 15}, s2);
  EXPECT_EQ(g2.width, 200);
  EXPECT_EQ(s2[0].gts[0].points[0].x, 2.0);
}

}  // namespace
}  // namespace dtcl::eval
