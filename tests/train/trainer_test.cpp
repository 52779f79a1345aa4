// The training loop on a tiny regression task: exact resume, the non-finite
// guard, sharded sampling, and two Gloo processes on loopback against one
// process on the combined batch.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <set>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/metrics_writer.h"
#include "test_paths.h"
#include "train/ablation_runner.h"
#include "train/checkpoint.h"
#include "train/distributed.h"
#include "train/launcher.h"
#include "train/trainer.h"

namespace dtcl::train {
namespace {

struct RegNetImpl : torch::nn::Module {
  explicit RegNetImpl(double dropout) {
    fc1 = register_module("fc1", torch::nn::Linear(3, 8));
    fc2 = register_module("fc2", torch::nn::Linear(8, 1));
    drop = register_module("drop", torch::nn::Dropout(dropout));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    return fc2->forward(drop->forward(torch::relu(fc1->forward(x))));
  }
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
  torch::nn::Dropout drop{nullptr};
};
TORCH_MODULE(RegNet);

/// y = x · (1, -2, 0.5) + 0.3 on fixed inputs; loss = MSE (+ 0.1 · L1 as a
/// second term). `nan_at` makes the loss NaN on the listed calls.
class RegressionTask : public TrainTask {
 public:
  RegressionTask(int64_t n, double dropout, std::set<int> nan_at = {})
      : nan_at_(std::move(nan_at)) {
    torch::manual_seed(123);
    x_ = torch::randn({n, 3});
    y_ = torch::matmul(x_, torch::tensor({1.0f, -2.0f, 0.5f})).unsqueeze(1) + 0.3f;
    torch::manual_seed(0);
    net_ = RegNet(dropout);
  }
  torch::nn::Module& model() override { return *net_; }
  int64_t num_train_samples() const override { return x_.size(0); }
  void begin_step() override { staged_.clear(); }
  /// Counts: the samples, so the step's loss is the mean over all of them.
  std::vector<double> load(const BatchRequest& req) override {
    const auto& idx = req.indices;
    auto t = torch::tensor(idx, torch::kLong);
    staged_.emplace_back(x_.index_select(0, t), y_.index_select(0, t));
    seen.push_back(idx);
    return {static_cast<double>(idx.size())};
  }
  LossTerms forward_loss(size_t micro, const StepCounts& counts) override {
    const auto& [bx, by] = staged_.at(micro);
    const double w = static_cast<double>(bx.size(0)) / counts.local.at(0);
    auto pred = net_->forward(bx);
    auto mse = torch::mse_loss(pred, by) * w;
    auto l1 = 0.1 * torch::l1_loss(pred, by) * w;
    if (nan_at_.count(calls_++)) mse = mse * std::numeric_limits<float>::quiet_NaN();
    LossTerms lt;
    lt.add("loss_mse", mse);
    lt.add("loss_l1", l1);
    return lt;
  }
  /// "mAP" = exp(-MSE over every sample), so a better fit scores higher.
  nlohmann::json evaluate(Distributed&) override {
    const double mse = torch::mse_loss(net_->forward(x_), y_).item<double>();
    return {{"mAP", std::exp(-mse)}, {"AP", {{"divider", std::exp(-mse)}}}, {"fps", 100.0}};
  }
  RegNet net_{nullptr};
  std::vector<std::vector<int64_t>> seen;

 private:
  std::set<int> nan_at_;
  int calls_ = 0;
  torch::Tensor x_, y_;
  std::vector<std::pair<torch::Tensor, torch::Tensor>> staged_;
};

TrainerOptions tiny_options(const std::string& work_dir) {
  TrainerOptions o;
  o.cfg.epochs = 3;
  o.batch_size = 2;
  o.cfg.optimizer.lr = 1e-2;
  o.cfg.schedule.warmup_iters = 3;
  o.cfg.clip_grad_norm = 1.0;
  o.cfg.log_interval = 2;
  o.cfg.eval_interval = 0;
  o.cfg.deterministic = true;
  o.seed = 5;
  o.work_dir = work_dir;
  o.config_hash = "cfg";
  return o;
}

TEST(ShardLayout, RanksAndForwardsSplitTheCombinedBatch) {
  // num_samples, seed, batch, accumulate, world size
  const ShardLayout one{12, 3, 4, 1, 1};
  const ShardLayout ranks{12, 3, 2, 1, 2};
  const ShardLayout forwards{12, 3, 2, 2, 1};
  ASSERT_EQ(one.iters_per_epoch(), 3);
  ASSERT_EQ(ranks.iters_per_epoch(), 3);
  ASSERT_EQ(forwards.iters_per_epoch(), 3);
  // One process with batch 4 sees exactly what two processes with batch 2
  // see, and what one process of batch 2 sees in two accumulated forwards.
  for (int64_t iter : {0, 1, 2, 5}) {
    auto r0 = ranks.indices(iter, 0, 0);
    auto r1 = ranks.indices(iter, 0, 1);
    r0.insert(r0.end(), r1.begin(), r1.end());
    EXPECT_EQ(one.indices(iter, 0, 0), r0) << "iter " << iter;
    auto f0 = forwards.indices(iter, 0, 0);
    auto f1 = forwards.indices(iter, 1, 0);
    f0.insert(f0.end(), f1.begin(), f1.end());
    EXPECT_EQ(one.indices(iter, 0, 0), f0) << "iter " << iter;
    EXPECT_EQ(one.request(iter, 0, 0).epoch, iter / 3);
  }
  // An epoch visits every sample once.
  std::set<int64_t> all;
  for (int64_t it = 0; it < 3; ++it) {
    for (int64_t i : one.indices(it, 0, 0)) all.insert(i);
  }
  EXPECT_EQ(all.size(), 12u);
  // Different epochs are shuffled differently.
  EXPECT_NE(one.indices(0, 0, 0), one.indices(3, 0, 0));
  // A forward or rank the layout does not have, and a split smaller than
  // one effective batch, are errors naming what is wrong.
  DTCL_EXPECT_THROW_CONTAINS(forwards.indices(0, 2, 0), "shard of forward 2 on rank 0");
  DTCL_EXPECT_THROW_CONTAINS((ShardLayout{3, 0, 2, 1, 2}.indices(0, 0, 0)),
                             "fewer than one effective batch of 4");
}

TEST(Trainer, ResumeReproducesUninterruptedLosses) {
  const std::string dir_a = test::make_temp_dir("resume_a");
  const std::string dir_b = test::make_temp_dir("resume_b");
  RegressionTask ta(8, 0.2);  // dropout: the RNG state must be restored too
  Distributed single(DistEnv{}, std::chrono::seconds(10));
  const TrainResult full = Trainer(tiny_options(dir_a), ta, single).run();
  ASSERT_TRUE(full.completed);
  ASSERT_EQ(full.losses.size(), 12u);  // 8 samples / batch 2 = 4 per epoch, 3 epochs

  {
    RegressionTask tb(8, 0.2);
    auto o = tiny_options(dir_b);
    o.cfg.max_iters = 5;
    const TrainResult first = Trainer(o, tb, single).run();
    EXPECT_FALSE(first.completed);
    EXPECT_EQ(first.end_iter, 5);
    ASSERT_EQ(first.losses.size(), 5u);
    for (size_t i = 0; i < 5; ++i) EXPECT_EQ(first.losses[i], full.losses[i]) << i;
  }
  RegressionTask tc(8, 0.2);
  {
    torch::NoGradGuard ng;  // a different start: the checkpoint must overwrite it
    for (auto& p : tc.model().parameters()) p.fill_(0.7f);
  }
  auto o = tiny_options(dir_b);
  o.resume = ResumeFrom::latest();
  const TrainResult rest = Trainer(o, tc, single).run();
  EXPECT_EQ(rest.start_iter, 5);
  ASSERT_EQ(rest.losses.size(), 7u);
  for (size_t i = 0; i < 7; ++i) EXPECT_EQ(rest.losses[i], full.losses[5 + i]) << "iter " << 5 + i;
  for (size_t k = 0; k < ta.model().parameters().size(); ++k) {
    EXPECT_TRUE(torch::equal(ta.model().parameters()[k], tc.model().parameters()[k]));
  }
  // Logs: metrics.jsonl has train records with the loss terms; the final
  // checkpoint records the config hash.
  const auto recs = read_metrics(dir_a + "/metrics.jsonl");
  ASSERT_EQ(recs.size(), 7u);  // every 2 of 12 iterations, then the final evaluation
  EXPECT_EQ(recs[5]["kind"].get<std::string>(), "train");
  EXPECT_EQ(recs[5]["iter"].get<int>(), 12);
  EXPECT_TRUE(recs[5].contains("loss_mse"));
  EXPECT_TRUE(recs[5].contains("data_share"));
  EXPECT_EQ(recs[6]["kind"].get<std::string>(), "eval");
  EXPECT_TRUE(recs[6].contains("mAP"));
  const auto meta = read_checkpoint_meta(dir_a + "/checkpoints/iter_000000012.ckpt");
  EXPECT_EQ(meta.iter, 12);
  EXPECT_EQ(meta.config_hash, "cfg");
  EXPECT_TRUE(std::filesystem::is_directory(dir_a + "/tb"));
}

// train.max_iters counts the run's steps from step 0 (mmcv's max_iters): a
// run stopped at 3 and resumed with max_iters 5 runs 2 more steps, and once
// more with the same command none.
TEST(Trainer, MaxItersCountsTheRunNotTheProcess) {
  const std::string dir = test::make_temp_dir("max_iters_run");
  Distributed single(DistEnv{}, std::chrono::seconds(10));
  auto o = tiny_options(dir);
  o.cfg.eval_interval = 0;
  o.cfg.max_iters = 3;
  RegressionTask a(8, 0.0);
  EXPECT_EQ(Trainer(o, a, single).run().end_iter, 3);
  o.resume = ResumeFrom::latest();
  o.cfg.max_iters = 5;
  RegressionTask b(8, 0.0);
  const TrainResult rb = Trainer(o, b, single).run();
  EXPECT_EQ(rb.start_iter, 3);
  EXPECT_EQ(rb.end_iter, 5);
  EXPECT_EQ(rb.losses.size(), 2u);
  RegressionTask c(8, 0.0);
  const TrainResult rc = Trainer(o, c, single).run();
  EXPECT_EQ(rc.start_iter, 5);
  EXPECT_EQ(rc.end_iter, 5);
  EXPECT_TRUE(rc.losses.empty());
}

TEST(Trainer, AStoppedRunIsEvaluatedAndCanBecomeBest) {
  const std::string dir = test::make_temp_dir("stop_eval");
  RegressionTask t(8, 0.0);
  Distributed single(DistEnv{}, std::chrono::seconds(10));
  auto o = tiny_options(dir);
  o.cfg.eval_interval = 2;  // epochs of 4 steps: periodic evaluation at step 8 only
  o.cfg.max_iters = 6;
  const TrainResult r = Trainer(o, t, single).run();
  EXPECT_FALSE(r.completed);
  // The stop at step 6 (mid-epoch) evaluates the last weights and, the
  // first score of the run, makes them the best checkpoint.
  const auto recs = read_metrics(dir + "/metrics.jsonl");
  ASSERT_FALSE(recs.empty());
  EXPECT_EQ(recs.back()["kind"].get<std::string>(), "eval");
  EXPECT_EQ(recs.back()["iter"].get<int>(), 6);
  EXPECT_EQ(read_checkpoint_meta(dir + "/checkpoints/best.ckpt").iter, 6);
}

// However a run ends, its last step is in metrics.jsonl: a 1-step run
// (log_interval 2) still writes its train record.
TEST(Trainer, TheLastStepIsAlwaysLogged) {
  const std::string dir = test::make_temp_dir("last_step_log");
  RegressionTask t(8, 0.0);
  Distributed single(DistEnv{}, std::chrono::seconds(10));
  auto o = tiny_options(dir);
  o.cfg.max_iters = 1;
  const TrainResult r = Trainer(o, t, single).run();
  EXPECT_EQ(r.end_iter, 1);
  const auto recs = read_metrics(dir + "/metrics.jsonl");
  ASSERT_FALSE(recs.empty());
  EXPECT_EQ(recs.front()["kind"].get<std::string>(), "train");
  EXPECT_EQ(recs.front()["iter"].get<int>(), 1);
  EXPECT_TRUE(recs.front().contains("loss_mse"));
  EXPECT_GT(recs.front()["s_per_iter"].get<double>(), 0.0);
}

TEST(Trainer, LossDecreases) {
  RegressionTask t(16, 0.0);
  Distributed single(DistEnv{}, std::chrono::seconds(10));
  auto o = tiny_options("");
  o.cfg.epochs = 25;
  o.batch_size = 4;
  const TrainResult r = Trainer(o, t, single).run();
  ASSERT_EQ(r.losses.size(), 100u);
  EXPECT_LT(r.losses.back(), 0.25 * r.losses.front());
}

TEST(Trainer, NonFiniteStepsAreSkippedThenStop) {
  Distributed single(DistEnv{}, std::chrono::seconds(10));
  {
    RegressionTask t(8, 0.0, {2});
    auto o = tiny_options("");
    o.cfg.epochs = 1;
    const TrainResult r = Trainer(o, t, single).run();
    EXPECT_EQ(r.skipped_steps, 1);
    EXPECT_TRUE(std::isnan(r.losses[2]));
    EXPECT_TRUE(std::isfinite(r.losses[3]));
    for (const auto& p : t.model().parameters()) EXPECT_TRUE(torch::isfinite(p).all().item<bool>());
  }
  RegressionTask t(8, 0.0, {1, 2, 3});
  auto o = tiny_options("");
  o.cfg.nonfinite_patience = 3;
  DTCL_EXPECT_THROW_WITH(Trainer(o, t, single).run(),
                         "train: 3 non-finite steps in a row (last: loss_mse); stopping — lower "
                         "the lr, enable clipping or check the data");
}

TEST(Trainer, TooFewSamplesIsAConfigError) {
  RegressionTask t(3, 0.0);
  Distributed single(DistEnv{}, std::chrono::seconds(10));
  auto o = tiny_options("");
  o.batch_size = 2;
  o.cfg.accumulate = 2;
  DTCL_EXPECT_THROW_WITH(Trainer(o, t, single).run(),
                         "data.batch_size: the training split has 3 samples, fewer than one "
                         "effective batch of 4 (world size 1 x batch 2 x accumulate 2)");
}

TEST(Trainer, AccumulationMatchesTheLargerBatch) {
  // batch 2 x accumulate 2 = batch 4 (no dropout; same samples per step).
  Distributed single(DistEnv{}, std::chrono::seconds(10));
  RegressionTask a(8, 0.0), b(8, 0.0);
  auto oa = tiny_options("");
  oa.batch_size = 4;
  auto ob = tiny_options("");
  ob.batch_size = 2;
  ob.cfg.accumulate = 2;
  const auto ra = Trainer(oa, a, single).run();
  const auto rb = Trainer(ob, b, single).run();
  ASSERT_EQ(ra.losses.size(), rb.losses.size());
  for (size_t i = 0; i < ra.losses.size(); ++i) EXPECT_NEAR(ra.losses[i], rb.losses[i], 1e-6);
  for (size_t k = 0; k < a.model().parameters().size(); ++k) {
    EXPECT_TRUE(torch::allclose(a.model().parameters()[k], b.model().parameters()[k], 1e-5, 1e-6));
  }
}

TEST(Ablation, RunsEveryVariantAndWritesTables) {
  const std::string dir = test::make_temp_dir("ablate");
  io::write_file_atomic(
      dir + "/base.yaml",
      "name: reg\ndata: {batch_size: 2}\ntrain:\n  epochs: 2\n  log_interval: 1\n"
      "  eval_interval: 1\n  optimizer: {lr: 0.01}\n  schedule: {warmup_iters: 0}\n");
  AblationGrid grid;
  grid.name = "lr";
  grid.variants = {{"lr=1e-2", {}},
                   {"+tiny-lr", {"train.optimizer.lr=1e-6"}},
                   {"broken", {"train.optimizer.lrr=1"}}};
  int built = 0;
  TaskFactory factory = [&](const ExperimentConfig&, const c10::Device&, Distributed&) {
    ++built;
    return std::make_unique<RegressionTask>(8, 0.0);
  };
  const auto rows = run_ablation(dir + "/base.yaml", {}, grid, dir + "/out", factory);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(built, 2);  // the broken variant fails before a task is built
  ASSERT_TRUE(rows[0].result.contains("mAP")) << rows[0].result.dump();
  ASSERT_TRUE(rows[1].result.contains("mAP")) << rows[1].result.dump();
  // Training with a sensible lr fits better than with lr 1e-6.
  EXPECT_GT(rows[0].result["mAP"].get<double>(), rows[1].result["mAP"].get<double>());
  EXPECT_EQ(rows[1].result["work_dir"].get<std::string>(), dir + "/out/plus_tiny-lr");
  EXPECT_NE(rows[2].result["error"].get<std::string>().find("train.optimizer.lrr"),
            std::string::npos);
  const std::string md = io::read_file(dir + "/out/lr.md");
  EXPECT_NE(md.find("| +tiny-lr |"), std::string::npos);
  EXPECT_NE(md.find("- broken: "), std::string::npos);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir + "/out/lr.json"));
  EXPECT_TRUE(std::filesystem::is_regular_file(dir + "/out/lr_1e-2/resolved_config.yaml"));
  // Re-running resumes each finished variant from its last checkpoint: no
  // further training, the same evaluation.
  const auto again = run_ablation(dir + "/base.yaml", {}, grid, dir + "/out", factory);
  EXPECT_DOUBLE_EQ(again[0].result["mAP"].get<double>(), rows[0].result["mAP"].get<double>());
}

// Worker side of the Gloo test: runs only when started by the test below.
TEST(DdpWorker, Train) {
  const char* out = std::getenv("DTCL_DDP_TEST_OUT");
  if (out == nullptr) GTEST_SKIP() << "started by Distributed.TwoGlooProcessesMatchOneProcess";
  Distributed dist(dist_env_from_environment(), std::chrono::seconds(60));
  RegressionTask t(16, 0.0);
  auto o = tiny_options("");
  o.batch_size = 2;  // per process
  o.cfg.epochs = 2;
  const TrainResult r = Trainer(o, t, dist).run();
  std::vector<torch::Tensor> params;
  for (auto& p : t.model().parameters()) params.push_back(p.detach().clone());
  params.push_back(torch::tensor(r.losses, torch::kFloat64));
  torch::save(params, std::string(out) + "/rank" + std::to_string(dist.rank()) + ".pt");
}

TEST(Distributed, TwoGlooProcessesMatchOneProcess) {
  const std::string dir = test::make_temp_dir("ddp");
  const int rc = launch_local_workers(2, "/proc/self/exe",
                                      {"dtcl_train_tests", "--gtest_filter=DdpWorker.Train"},
                                      {"DTCL_DDP_TEST_OUT=" + dir, "DTCL_THREADS=1"});
  ASSERT_EQ(rc, 0);

  Distributed single(DistEnv{}, std::chrono::seconds(10));
  RegressionTask t(16, 0.0);
  auto o = tiny_options("");
  o.batch_size = 4;  // the combined batch
  o.cfg.epochs = 2;
  const TrainResult r = Trainer(o, t, single).run();
  const auto params = t.model().parameters();
  for (int rank : {0, 1}) {
    std::vector<torch::Tensor> got;
    torch::load(got, dir + "/rank" + std::to_string(rank) + ".pt");
    ASSERT_EQ(got.size(), params.size() + 1);
    // Tolerance 1e-5: the all-reduce averages two half-batch means instead of
    // one four-sample mean, so float32 rounding differs slightly per step.
    for (size_t k = 0; k < params.size(); ++k) {
      EXPECT_TRUE(torch::allclose(got[k], params[k], 1e-5, 1e-5))
          << "rank " << rank << " param " << k << " max diff "
          << (got[k] - params[k]).abs().max().item<double>();
    }
    const auto losses = got.back();
    ASSERT_EQ(losses.numel(), static_cast<int64_t>(r.losses.size()));
    for (size_t i = 0; i < r.losses.size(); ++i) {
      EXPECT_NEAR(losses[i].item<double>(), r.losses[i], 1e-5);
    }
  }
}

TEST(Distributed, MalformedEnvironmentIsAUsageError) {
  ::setenv("WORLD_SIZE", "two", 1);
  DTCL_EXPECT_THROW_WITH(dist_env_from_environment(),
                         "WORLD_SIZE: expected an integer >= 1, got 'two'");
  ::setenv("WORLD_SIZE", "2", 1);
  ::setenv("RANK", "2", 1);
  DTCL_EXPECT_THROW_WITH(dist_env_from_environment(), "RANK: must be < WORLD_SIZE (2), got 2");
  ::unsetenv("WORLD_SIZE");
  ::unsetenv("RANK");
  const DistEnv e = dist_env_from_environment();
  EXPECT_EQ(e.world_size, 1);
  EXPECT_EQ(e.rank, 0);
}

}  // namespace
}  // namespace dtcl::train
