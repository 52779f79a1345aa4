// `dtcl demo` end to end on a small synthetic world: it scores the untrained
// model, trains the requested steps, writes checkpoint, results, metrics and
// pictures, and resumes in the same work directory; bad options are named.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/atomic_file.h"
#include "run_dtcl.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;
using dtcl::test::run_dtcl;

bool has(const std::string& out, const std::string& s) { return out.find(s) != std::string::npos; }

// A 2-scene world (1 train + 1 val scene of 3 frames); its directory.
std::string demo_world() { return dtcl::test::tiny_cli_world("cli_demo_world"); }

// Files of `dir` whose name ends with `suffix`.
size_t count_ending(const std::string& dir, const std::string& suffix) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    n += name.size() >= suffix.size() &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  }
  return n;
}

TEST(DemoCli, TrainsEvaluatesAndDraws) {
  const std::string work = dtcl::test::make_temp_dir("cli_demo");
  const auto r =
      run_dtcl("demo --scenes 2 --data " + demo_world() + " --work-dir " + work +
               " --minutes 10 --pictures 1 --set train.max_iters=3 --set train.eval_interval=100");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "demo: using the dataset in " + demo_world())) << r.output;
  // Both splits' GT comes from the prepare cache the demo builds (or finds).
  EXPECT_TRUE(has(r.output, "train: ")) << r.output;
  EXPECT_TRUE(has(r.output, demo_world() + "/.dtcl_cache/nuscenes-train")) << r.output;
  EXPECT_TRUE(has(r.output, demo_world() + "/.dtcl_cache/nuscenes-val")) << r.output;
  EXPECT_TRUE(has(r.output, "demo: untrained mAP ")) << r.output;
  // The summary: steps of the schedule, per-class AP before -> after, and
  // where the pictures, the merged scene map and the video are.
  EXPECT_TRUE(has(r.output, "demo: training      3 of ")) << r.output;
  EXPECT_FALSE(has(r.output, "STOPPED by the time budget")) << r.output;
  for (const char* row : {"demo:   divider       0.", "demo:   ped_crossing  0.",
                          "demo:   boundary      0.", "demo:   mAP           0."}) {
    EXPECT_TRUE(has(r.output, row)) << row << "\n" << r.output;
  }
  EXPECT_TRUE(has(r.output, "demo: pictures      " + work + "/pictures/ (1 PNG")) << r.output;
  EXPECT_TRUE(has(r.output, "demo: scene map     " + work + "/scene/scene_")) << r.output;
  EXPECT_TRUE(fs::exists(work + "/checkpoints/iter_000000003.ckpt"));
  const auto results = nlohmann::json::parse(dtcl::io::read_file(work + "/results.json"));
  EXPECT_TRUE(results.contains("results")) << results.dump().substr(0, 300);
  EXPECT_EQ(count_ending(work + "/pictures", ".png"), 1u);
  EXPECT_EQ(count_ending(work + "/scene", "_merged.png"), 1u);
  EXPECT_EQ(count_ending(work + "/scene", ".avi"), 1u);
  const auto m = nlohmann::json::parse(dtcl::io::read_file(work + "/metrics.json"));
  EXPECT_EQ(m.at("train_steps").get<int>(), 3);
  EXPECT_FALSE(m.at("stopped_by_time_budget").get<bool>());
  EXPECT_GT(m.at("train_seconds").get<double>(), 0.0);
  ASSERT_TRUE(m.at("mAP").is_number());
  ASSERT_TRUE(m.at("untrained_mAP").is_number());
  EXPECT_GE(m.at("mAP").get<double>(), 0.0);
  EXPECT_LE(m.at("mAP").get<double>(), 1.0);
  // C-mAP beside mAP: the val split streamed scene by scene.
  EXPECT_TRUE(has(r.output, "C-AP / C-mAP of the trained model, streamed")) << r.output;
  const auto& cons = m.at("consistency");
  EXPECT_TRUE(cons.at("streamed").get<bool>());
  ASSERT_TRUE(cons.at("C-mAP").is_number());
  EXPECT_GE(cons.at("C-mAP").get<double>(), 0.0);
  EXPECT_LE(cons.at("C-mAP").get<double>(), 1.0);
  EXPECT_EQ(cons.at("C-AP_mean").size(), 3u);
  // The final weights are scored: the run's last checkpoint.
  EXPECT_EQ(m.at("checkpoint").get<std::string>(), work + "/checkpoints/iter_000000003.ckpt");

  // A second demo in the same work directory resumes instead of starting
  // over: max_iters counts the run's steps (mmcv's), so it stops at 5.
  const auto again =
      run_dtcl("demo --scenes 2 --data " + demo_world() + " --work-dir " + work +
               " --minutes 10 --pictures 0 --set train.max_iters=5 --set train.eval_interval=100");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_TRUE(
      has(again.output, "resumed from " + work + "/checkpoints/iter_000000003.ckpt at iteration 3"))
      << again.output;
  EXPECT_TRUE(has(again.output, "demo: training      5 of ")) << again.output;
}

// The per-step training losses of a work directory's metrics.jsonl.
std::vector<double> step_losses(const std::string& work) {
  std::vector<double> out;
  std::istringstream lines(dtcl::io::read_file(work + "/metrics.jsonl"));
  for (std::string line; std::getline(lines, line);) {
    const auto rec = nlohmann::json::parse(line);
    if (rec.at("kind") == "train") out.push_back(rec.at("loss").get<double>());
  }
  return out;
}

TEST(DemoCli, TheSameRunGivesBitwiseTheSameNumbers) {
  // Seeded initialisation, sample order, augmentation and prefetching, at a
  // fixed thread count: two runs agree to the last bit in every step's loss,
  // every predicted vector and every AP.
  std::vector<std::string> works;
  for (int run = 0; run < 2; ++run) {
    works.push_back(dtcl::test::make_temp_dir("cli_demo_repro"));
    const auto r =
        run_dtcl("demo --scenes 2 --data " + demo_world() + " --work-dir " + works.back() +
                 " --pictures 0 --set train.max_iters=3 --set train.log_interval=1"
                 " --set train.eval_interval=100");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  const std::vector<double> a = step_losses(works[0]), b = step_losses(works[1]);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a.front(), a.back());  // it trained
  const auto ra = nlohmann::json::parse(dtcl::io::read_file(works[0] + "/results.json"));
  const auto rb = nlohmann::json::parse(dtcl::io::read_file(works[1] + "/results.json"));
  ASSERT_FALSE(ra.at("results").empty());
  EXPECT_EQ(ra.at("results"), rb.at("results"));
  const auto ma = nlohmann::json::parse(dtcl::io::read_file(works[0] + "/metrics.json"));
  const auto mb = nlohmann::json::parse(dtcl::io::read_file(works[1] + "/metrics.json"));
  for (const char* key : {"mAP", "untrained_mAP", "AP"}) EXPECT_EQ(ma.at(key), mb.at(key)) << key;
  for (const char* key : {"C-mAP", "C-AP"}) {
    EXPECT_EQ(ma.at("consistency").at(key), mb.at("consistency").at(key)) << key;
  }
}

TEST(DemoCli, ANonPositiveBudgetIsAUsageError) {
  // --minutes must be positive: a usage error naming the option.
  const auto r = run_dtcl("demo --scenes 2 --data " + demo_world() + " --minutes 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r.output, "--minutes: must be > 0, got 0")) << r.output;
}

TEST(DemoCli, AWorldOfAnotherSizeIsNamedNotUsed) {
  // The 2-scene world asked for as a 3-scene one: a usage error naming the
  // directory, both counts and the option that uses it as it is.
  const auto r = run_dtcl("demo --scenes 3 --data " + demo_world() + " --minutes 1");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r.output, demo_world() + ": holds a world of 2 scenes, the demo asks for 3 "
                                           "(--scenes): pass --scenes 2 to train on it"))
      << r.output;
  EXPECT_FALSE(has(r.output, "demo: untrained mAP")) << r.output;
}

}  // namespace
