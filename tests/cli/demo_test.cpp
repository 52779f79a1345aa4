// `dtcl demo` end to end on a small synthetic world: it scores the untrained
// model, trains the requested steps, writes checkpoint, results, metrics and
// pictures, and resumes in the same work directory; bad options are named.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/io/atomic_file.h"
#include "run_dtcl.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;
using dtcl::test::run_dtcl;

bool has(const std::string& out, const std::string& s) { return out.find(s) != std::string::npos; }

// A 2-scene world (1 train + 1 val scene of 3 frames); its directory.
std::string demo_world() {
  static const std::string dir = [] {
    const std::string d = dtcl::test::make_temp_dir("cli_demo_world");
    const auto r = run_dtcl("synth --out " + d + " --scenes 2 --frames 3 --seed 0 --threads 2 --quiet" +
                            " --base-config " + dtcl::test::source_dir() +
                            "/configs/dtcl_tiny_synth.yaml");
    EXPECT_EQ(r.code, 0) << r.output;
    return d;
  }();
  return dir;
}

TEST(DemoCli, TrainsEvaluatesAndDraws) {
  const std::string work = dtcl::test::make_temp_dir("cli_demo");
  const auto r = run_dtcl("demo --data " + demo_world() + " --work-dir " + work +
                          " --minutes 10 --pictures 1 --set train.max_iters=3 --set train.eval_interval=100");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "demo: using the dataset in " + demo_world())) << r.output;
  EXPECT_TRUE(has(r.output, "demo: untrained mAP ")) << r.output;
  EXPECT_TRUE(has(r.output, "demo: trained 3 steps in ")) << r.output;
  EXPECT_TRUE(has(r.output, "mAP ")) << r.output;
  EXPECT_TRUE(fs::exists(work + "/checkpoints/iter_000000003.ckpt"));
  const auto results = nlohmann::json::parse(dtcl::io::read_file(work + "/results.json"));
  EXPECT_TRUE(results.contains("results")) << results.dump().substr(0, 300);
  size_t pictures = 0;
  for (const auto& e : fs::directory_iterator(work + "/pictures")) pictures += e.path().extension() == ".png";
  EXPECT_EQ(pictures, 1u);
  const auto m = nlohmann::json::parse(dtcl::io::read_file(work + "/metrics.json"));
  EXPECT_EQ(m.at("train_steps").get<int>(), 3);
  EXPECT_GT(m.at("train_seconds").get<double>(), 0.0);
  ASSERT_TRUE(m.at("mAP").is_number());
  ASSERT_TRUE(m.at("untrained_mAP").is_number());
  EXPECT_GE(m.at("mAP").get<double>(), 0.0);
  EXPECT_LE(m.at("mAP").get<double>(), 1.0);
  EXPECT_EQ(m.at("checkpoint").get<std::string>(), work + "/checkpoints/best.ckpt");

  // A second demo in the same work directory resumes instead of starting
  // over: max_iters counts this run's steps, so 3 + 2 = 5.
  const auto again = run_dtcl("demo --data " + demo_world() + " --work-dir " + work +
                              " --minutes 10 --pictures 0 --set train.max_iters=2 --set train.eval_interval=100");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_TRUE(has(again.output, "resumed from " + work + "/checkpoints/iter_000000003.ckpt at iteration 3"))
      << again.output;
  EXPECT_TRUE(has(again.output, "demo: trained 5 steps in ")) << again.output;
}

TEST(DemoCli, ANonPositiveBudgetIsAUsageError) {
  // --minutes must be positive: a usage error naming the option.
  const auto r = run_dtcl("demo --data " + demo_world() + " --minutes 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r.output, "--minutes: must be > 0, got 0")) << r.output;
}

}  // namespace
