// `dtcl infer`, `dtcl eval CONFIG CKPT` and `dtcl vis CONFIG` end to end on a
// tiny synthetic dataset with a randomly initialised tiny model: raw-image
// inference on a sample's own images and written calibration reproduces the
// sample's vectors, its usage errors, the checkpoint's C-mAP on the streamed
// split, and the files `dtcl vis CONFIG --scene` writes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "eval/map_json.h"
#include "models/dtcl_mapper.h"
#include "run_dtcl.h"
#include "synth/synth_dataset.h"
#include "synth_test_options.h"
#include "test_paths.h"
#include "train/checkpoint.h"
#include "train/experiment_config.h"

namespace dtcl {
namespace {

namespace fs = std::filesystem;
using test::run_dtcl;

// Smaller than the tiny config so that each command runs in seconds.
const std::vector<std::string> kSets{"data.image_scale=0.25", "model.num_queries=8",
                                     "model.embed_dims=32"};

struct World {
  std::string config, ckpt, sets;
  std::unique_ptr<data::Dataset> val;
};

// Two scenes of three key frames and a random-weights checkpoint, shared by
// the tests of this file.
const World& world() {
  static const World w = [] {
    const synth::SynthOptions o = test::synth_test_options("cli_infer_vis_ds", 2, 3, 0);
    synth::generate_dataset(o);
    World r;
    r.config = o.out + "/config.yaml";
    for (const std::string& s : kSets) r.sets += " --set " + s;
    const train::ExperimentConfig cfg = train::load_experiment(r.config, kSets).config;
    torch::manual_seed(0);
    auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
    r.ckpt = o.out + "/random.ckpt";
    train::save_checkpoint(r.ckpt, *model, nullptr, train::CheckpointMeta{});
    r.val = data::make_dataset(cfg.data, cfg.data.val_split);
    return r;
  }();
  return w;
}

eval::ResultsFile read_results(const std::string& path) {
  return eval::read_results_file(path, {"divider", "ped_crossing", "boundary"});
}

TEST(CliInfer, RawImagesWithTheSamplesCalibrationGiveTheSampleVectors) {
  const World& w = world();
  // The scene's first frame: its history is itself, as for raw inputs.
  const data::Sample s = w.val->sample(0);
  ASSERT_EQ(s.current.frame_index, 0);
  const std::string dir = test::make_temp_dir("cli_infer_roundtrip");
  auto r = run_dtcl("infer " + w.config + " " + w.ckpt + w.sets + " --sample " + s.current.token +
                    " --write-calib " + dir + "/calib.json --out " + dir + "/sample");
  ASSERT_EQ(r.code, 0) << r.output;
  std::string images;
  for (const data::CameraInfo& c : s.current.cameras) images += " --image " + c.image_path;
  r = run_dtcl("infer " + w.config + " " + w.ckpt + w.sets + images + " --calib " + dir +
               "/calib.json --out " + dir + "/raw");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir + "/raw/" + s.current.token + ".png"));

  const eval::ResultsFile a = read_results(dir + "/sample/results.json");
  const eval::ResultsFile b = read_results(dir + "/raw/results.json");
  ASSERT_EQ(a.tokens, std::vector<std::string>{s.current.token});
  ASSERT_EQ(b.tokens, a.tokens);
  ASSERT_EQ(a.vectors[0].size(), 24u);  // top min(50, 8 queries x 3 classes)
  ASSERT_EQ(b.vectors[0].size(), a.vectors[0].size());
  for (size_t i = 0; i < a.vectors[0].size(); ++i) {
    const ScoredInstance &x = a.vectors[0][i], &y = b.vectors[0][i];
    EXPECT_EQ(x.label, y.label) << i;
    EXPECT_NEAR(x.score, y.score, 1e-6) << i;
    ASSERT_EQ(x.points.size(), y.points.size());
    for (size_t k = 0; k < x.points.size(); ++k) {
      EXPECT_NEAR(x.points[k].x, y.points[k].x, 1e-5);
      EXPECT_NEAR(x.points[k].y, y.points[k].y, 1e-5);
    }
  }

  // The vectors do depend on the calibration: 10 % longer focal lengths
  // move them.
  nlohmann::json calib = nlohmann::json::parse(std::ifstream(dir + "/calib.json"));
  for (auto& cam : calib["cameras"]) {
    cam["intrinsics"][0][0] = cam["intrinsics"][0][0].get<double>() * 1.1;
    cam["intrinsics"][1][1] = cam["intrinsics"][1][1].get<double>() * 1.1;
  }
  std::ofstream(dir + "/zoomed.json") << calib.dump();
  r = run_dtcl("infer " + w.config + " " + w.ckpt + w.sets + images + " --calib " + dir +
               "/zoomed.json --out " + dir + "/zoomed");
  ASSERT_EQ(r.code, 0) << r.output;
  const eval::ResultsFile z = read_results(dir + "/zoomed/results.json");
  double max_diff = 0.0;
  for (size_t i = 0; i < z.vectors[0].size(); ++i)
    for (size_t k = 0; k < z.vectors[0][i].points.size(); ++k)
      max_diff =
          std::max(max_diff, std::abs(z.vectors[0][i].points[k].x - a.vectors[0][i].points[k].x));
  EXPECT_GT(max_diff, 1e-3);
}

// --raw-out: every query's final-layer scores and metre points before top-k;
// the results file's top-k is a selection of those numbers. --raw-detail: the
// stage tensors as .npy with their shapes in index.json.
TEST(CliInfer, RawOutIsEveryQueryBeforeTopK) {
  const World& w = world();
  const data::Sample s = w.val->sample(0);
  const std::string dir = test::make_temp_dir("cli_infer_raw");
  auto r =
      run_dtcl("infer " + w.config + " " + w.ckpt + w.sets + " --sample " + s.current.token +
               " --out " + dir + " --raw-out " + dir + "/raw.json --raw-detail " + dir + "/detail");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json raw = nlohmann::json::parse(std::ifstream(dir + "/raw.json"));
  const auto& scores = raw["scores"];
  const auto& pts = raw["pts"];
  ASSERT_EQ(scores.size(), 8u);     // model.num_queries=8
  ASSERT_EQ(scores[0].size(), 3u);  // classes
  ASSERT_EQ(pts.size(), 8u);
  ASSERT_EQ(pts[0][0].size(), 2u);
  const eval::ResultsFile res = read_results(dir + "/results.json");
  ASSERT_EQ(res.vectors[0].size(), 24u);
  for (const ScoredInstance& v : res.vectors[0]) {
    // The (query, class) of this vector: the raw entry with its score.
    int found = -1;
    for (int q = 0; q < 8; ++q) {
      if (std::abs(scores[q][v.label].get<double>() - v.score) < 1e-6) found = q;
    }
    ASSERT_GE(found, 0) << "score " << v.score;
    ASSERT_EQ(pts[found].size(), v.points.size());
    for (size_t k = 0; k < v.points.size(); ++k) {
      EXPECT_NEAR(pts[found][k][0].get<double>(), v.points[k].x, 1e-4);
      EXPECT_NEAR(pts[found][k][1].get<double>(), v.points[k].y, 1e-4);
    }
  }
  const nlohmann::json index = nlohmann::json::parse(std::ifstream(dir + "/detail/index.json"));
  for (const char* name : {"neck_0", "bev", "bev_tokens", "dec_0_scores", "dec_0_pts"}) {
    ASSERT_TRUE(index.contains(name)) << name;
    int64_t numel = 1;
    for (const auto& d : index[name]["shape"]) numel *= d.get<int64_t>();
    // float32 payload after a 64-byte-aligned NumPy 1.0 header.
    const auto size = static_cast<int64_t>(fs::file_size(dir + "/detail/" + name + ".npy"));
    EXPECT_EQ((size - numel * 4) % 64, 0) << name;
    EXPECT_GT(size, numel * 4) << name;
  }
  EXPECT_EQ(index["dec_0_pts"]["shape"], nlohmann::json({8, pts[0].size(), 2}));
  EXPECT_EQ(index["bev"]["shape"][0], 32);  // model.embed_dims=32
}

TEST(CliInfer, UsageErrorsOfRawInputs) {
  const World& w = world();
  const data::Sample s = w.val->sample(0);
  const std::string dir = test::make_temp_dir("cli_infer_errors");
  auto r = run_dtcl("infer " + w.config + " " + w.ckpt + w.sets + " --sample " + s.current.token +
                    " --write-calib " + dir + "/calib.json --out " + dir);
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_dtcl("infer " + w.config + " " + w.ckpt + " --image " + s.current.cameras[0].image_path +
               " --calib " + dir + "/calib.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.output,
            "error: --image: expected 6 images, one per camera in data.cameras order (CAM_FRONT, "
            "CAM_FRONT_RIGHT, CAM_FRONT_LEFT, CAM_BACK, CAM_BACK_LEFT, CAM_BACK_RIGHT), got 1\n");
  r = run_dtcl("infer " + w.config + " " + w.ckpt + " --image a.jpg");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.output, "error: --calib: raw images need a calibration JSON\n");
  r = run_dtcl("infer " + w.config + " " + w.ckpt);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.output,
            "error: infer: give either --sample TOKEN or --image PATH (per camera) with --calib "
            "FILE\n");
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

TEST(CliEval, ConsistencyStreamsTheSplitAndReportsCmapBesideMap) {
  const World& w = world();
  const std::string dir = test::make_temp_dir("cli_eval_stream");
  // Batch 1 in both runs: the streamed frames get exactly the batched ones'
  // predictions (a model without fusion carries nothing).
  const std::string base = "eval " + w.config + " " + w.ckpt + w.sets + " --set data.batch_size=1";
  auto r = run_dtcl(base + " --consistency --out " + dir + "/streamed.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("samples streamed scene by scene"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mean (mAP / C-mAP)"), std::string::npos) << r.output;
  const nlohmann::json streamed = read_json(dir + "/streamed.json");
  EXPECT_TRUE(streamed.at("streaming").get<bool>());
  EXPECT_EQ(streamed.at("consistency").at("identities"), "built");
  ASSERT_TRUE(streamed.at("consistency").at("C-mAP").is_number());
  r = run_dtcl(base + " --out " + dir + "/batched.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.find("streamed scene by scene"), std::string::npos) << r.output;
  const nlohmann::json batched = read_json(dir + "/batched.json");
  EXPECT_FALSE(batched.at("streaming").get<bool>());
  EXPECT_FALSE(batched.contains("consistency"));
  EXPECT_EQ(batched.at("AP"), streamed.at("AP"));
  EXPECT_EQ(batched.at("dataset_hash"), streamed.at("dataset_hash"));  // same order
}

TEST(CliVis, ConfigAndSceneWriteEveryPicture) {
  const World& w = world();
  const std::string dir = test::make_temp_dir("cli_vis_scene");
  auto r = run_dtcl("eval " + w.config + " " + w.ckpt + w.sets + " --write-results " + dir +
                    "/results.json");
  ASSERT_EQ(r.code, 0) << r.output;
  const data::Sample first = w.val->sample(0);
  const std::string scene = first.current.scene;
  r = run_dtcl("vis " + w.config + w.sets + " --results " + dir + "/results.json --out " + dir +
               "/vis --scene " + scene + " --score-thr 0 --video " + dir + "/vis/scene.avi");
  ASSERT_EQ(r.code, 0) << r.output;
  int frames = 0;
  for (size_t i = 0; i < w.val->size(); ++i) {
    const data::Sample s = w.val->sample(i);
    const std::string stem = dir + "/vis/vis_" + s.current.token;
    const bool in_scene = s.current.scene == scene;
    frames += in_scene ? 1 : 0;
    for (const char* kind : {"_bev.png", "_raster.png", "_cameras.png"})
      EXPECT_EQ(fs::exists(stem + kind), in_scene) << stem << kind;
  }
  EXPECT_EQ(frames, 3);
  EXPECT_NE(r.output.find("drew 3 sample(s)"), std::string::npos) << r.output;
  // Six camera tiles, 3 per row, 480 px wide each.
  const cv::Mat cams = cv::imread(dir + "/vis/vis_" + first.current.token + "_cameras.png");
  EXPECT_EQ(cams.cols, 3 * 480);
  const cv::Mat merged = cv::imread(dir + "/vis/scene_" + scene + "_merged.png");
  EXPECT_GT(merged.cols, 0);
  EXPECT_GT(fs::file_size(dir + "/vis/scene.avi"), 0u);

  r = run_dtcl("vis " + w.config + w.sets + " --results " + dir + "/results.json --scene nope");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("no results token is a sample of"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace dtcl
