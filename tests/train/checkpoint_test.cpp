// Checkpoints: round trip of model, optimiser and RNG state; a writer killed
// mid-write leaves the previous checkpoint loadable; keep-last-N; errors.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "test_paths.h"
#include "train/checkpoint.h"
#include "train/resume.h"

namespace dtcl::train {
namespace {

torch::nn::Linear make_linear(float value) {
  torch::nn::Linear l(3, 2);
  torch::NoGradGuard ng;
  l->weight.fill_(value);
  l->bias.fill_(-value);
  return l;
}

TEST(Checkpoint, RoundTripModelOptimiserRngMeta) {
  const std::string dir = test::make_temp_dir("ckpt_rt");
  auto m = make_linear(0.5f);
  torch::optim::AdamW opt(m->parameters(), torch::optim::AdamWOptions(1e-2));
  m->forward(torch::ones({4, 3})).sum().backward();
  opt.step();
  CheckpointMeta meta;
  meta.iter = 7;
  meta.epoch = 1;
  meta.config_hash = "abc";
  meta.dataset_hash = "d1";
  meta.best_map = 0.25;
  meta.eval = {{"mAP", 0.25}};
  torch::manual_seed(42);
  save_checkpoint(dir + "/a.ckpt", *m, &opt, meta);
  const double next_random = torch::rand({1}).item<double>();

  auto m2 = make_linear(9.0f);
  torch::optim::AdamW opt2(m2->parameters(), torch::optim::AdamWOptions(1e-2));
  torch::manual_seed(7);
  const CheckpointMeta got = load_checkpoint(dir + "/a.ckpt", *m2, &opt2);
  EXPECT_EQ(got.iter, 7);
  EXPECT_EQ(got.epoch, 1);
  EXPECT_EQ(got.config_hash, "abc");
  EXPECT_EQ(got.dataset_hash, "d1");
  EXPECT_DOUBLE_EQ(got.best_map, 0.25);
  EXPECT_DOUBLE_EQ(got.eval["mAP"].get<double>(), 0.25);
  EXPECT_TRUE(torch::equal(m->weight, m2->weight));
  EXPECT_TRUE(torch::equal(m->bias, m2->bias));
  // The RNG continues where it was when the checkpoint was written.
  EXPECT_DOUBLE_EQ(torch::rand({1}).item<double>(), next_random);
  // The optimiser state (Adam moments, step) came back: one more identical
  // step on both gives identical parameters.
  for (auto* pair : {&opt, &opt2}) pair->zero_grad();
  m->forward(torch::ones({4, 3})).sum().backward();
  m2->forward(torch::ones({4, 3})).sum().backward();
  opt.step();
  opt2.step();
  EXPECT_TRUE(torch::allclose(m->weight, m2->weight, 0, 0));
}

TEST(Checkpoint, KilledWriterLeavesPreviousLoadable) {
  const std::string dir = test::make_temp_dir("ckpt_kill");
  const std::string path = dir + "/iter_000000001.ckpt";
  auto good = make_linear(1.0f);
  CheckpointMeta meta;
  meta.iter = 1;
  save_checkpoint(path, *good, nullptr, meta);
  const std::string good_bytes = io::read_file(path);

  // A child process starts overwriting the checkpoint through the atomic
  // writer, writes half of a new one and is killed mid-write.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    io::write_atomic(path, [&](const std::string& tmp) {
      std::ofstream out(tmp, std::ios::binary);
      out.write(good_bytes.data(), static_cast<std::streamsize>(good_bytes.size() / 2));
      out.flush();
      ::raise(SIGKILL);
    });
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);

  auto loaded = make_linear(5.0f);
  const CheckpointMeta got = load_checkpoint(path, *loaded, nullptr);
  EXPECT_EQ(got.iter, 1);
  EXPECT_TRUE(torch::equal(loaded->weight, good->weight));
  // The manager ignores the torn temporary file.
  CheckpointManager mgr(dir, 0);
  ASSERT_TRUE(mgr.latest().has_value());
  EXPECT_EQ(*mgr.latest(), path);
  EXPECT_EQ(mgr.list().size(), 1u);
}

TEST(Checkpoint, TornFileIsAnIoError) {
  const std::string dir = test::make_temp_dir("ckpt_torn");
  auto m = make_linear(1.0f);
  save_checkpoint(dir + "/x.ckpt", *m, nullptr, CheckpointMeta{});
  const std::string bytes = io::read_file(dir + "/x.ckpt");
  io::write_file_atomic(dir + "/torn.ckpt", bytes.substr(0, bytes.size() / 2));
  DTCL_EXPECT_THROW_CONTAINS(load_checkpoint(dir + "/torn.ckpt", *m, nullptr),
                             "torn.ckpt: not a readable checkpoint: ");
  DTCL_EXPECT_THROW_WITH(load_checkpoint(dir + "/missing.ckpt", *m, nullptr),
                         dir + "/missing.ckpt: checkpoint not found");
}

TEST(Checkpoint, UnwritableDirectoryIsAnError) {
  auto m = make_linear(1.0f);
  DTCL_EXPECT_THROW_WITH(
      save_checkpoint("/nonexistent_dtcl_dir/a.ckpt", *m, nullptr, CheckpointMeta{}),
      "/nonexistent_dtcl_dir/a.ckpt: directory does not exist: /nonexistent_dtcl_dir");
}

TEST(Checkpoint, MismatchedModelIsADataError) {
  const std::string dir = test::make_temp_dir("ckpt_mismatch");
  auto m = make_linear(1.0f);
  save_checkpoint(dir + "/a.ckpt", *m, nullptr, CheckpointMeta{});
  torch::nn::Linear other(4, 2);
  DTCL_EXPECT_THROW_WITH(load_checkpoint(dir + "/a.ckpt", *other, nullptr),
                         dir +
                             "/a.ckpt: does not match the model: 'weight' has shape [2, 3] in "
                             "the checkpoint, [2, 4] in the model");
  torch::nn::Sequential two(torch::nn::Linear(3, 2), torch::nn::Linear(2, 2));
  DTCL_EXPECT_THROW_WITH(load_checkpoint(dir + "/a.ckpt", *two, nullptr),
                         dir +
                             "/a.ckpt: does not match the model: no tensor '0.weight' in the "
                             "checkpoint");
}

// train.load_from (mmdet's load_checkpoint(strict=False)): what matches by
// name and shape is copied, every other key is named.
TEST(Checkpoint, PartialLoadCopiesMatchesAndNamesTheRest) {
  const std::string dir = test::make_temp_dir("ckpt_partial");
  torch::nn::Sequential a(torch::nn::Linear(3, 4), torch::nn::Linear(4, 2),
                          torch::nn::Linear(1, 1));
  save_checkpoint(dir + "/a.ckpt", *a, nullptr, CheckpointMeta{});
  // Layer 0 matches, layer 1 has another shape, layer 2 is new; a's layer 2
  // has another shape too.
  torch::nn::Sequential b(torch::nn::Linear(3, 4), torch::nn::Linear(4, 5),
                          torch::nn::Linear(2, 2));
  const PartialLoad r = load_weights_partial(dir + "/a.ckpt", *b);
  EXPECT_EQ(r.copied, 2);
  EXPECT_TRUE(torch::equal(b[0]->as<torch::nn::LinearImpl>()->weight,
                           a[0]->as<torch::nn::LinearImpl>()->weight));
  ASSERT_EQ(r.mismatched.size(), 4u);
  EXPECT_EQ(r.mismatched[0], "1.weight: [2, 4] in the checkpoint, [5, 4] in the model");
  EXPECT_TRUE(r.missing.empty());
  torch::nn::Sequential c(torch::nn::Linear(3, 4));
  const PartialLoad rc = load_weights_partial(dir + "/a.ckpt", *c);
  EXPECT_EQ(rc.copied, 2);
  EXPECT_EQ(rc.unexpected, (std::vector<std::string>{"1.bias", "1.weight", "2.bias", "2.weight"}));
  torch::nn::Sequential d(torch::nn::Linear(3, 4), torch::nn::Linear(4, 2), torch::nn::Linear(1, 1),
                          torch::nn::Linear(1, 3));
  EXPECT_EQ(load_weights_partial(dir + "/a.ckpt", *d).missing,
            (std::vector<std::string>{"3.weight", "3.bias"}));
  // Nothing in common is an error naming the file.
  torch::nn::Sequential e(torch::nn::Linear(7, 7));
  DTCL_EXPECT_THROW_CONTAINS(load_from(dir + "/a.ckpt", *e, false), "no tensor matches the model");
}

TEST(CheckpointManager, KeepsLastNAndFindsLatest) {
  const std::string dir = test::make_temp_dir("ckpt_mgr");
  auto m = make_linear(1.0f);
  CheckpointManager mgr(dir, 2);
  EXPECT_FALSE(mgr.latest().has_value());
  for (int64_t it : {5, 10, 15}) {
    CheckpointMeta meta;
    meta.iter = it;
    mgr.save(*m, nullptr, meta);
  }
  const auto all = mgr.list();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0], dir + "/iter_000000010.ckpt");
  EXPECT_EQ(*mgr.latest(), dir + "/iter_000000015.ckpt");
  CheckpointMeta b;
  b.iter = 10;
  b.best_map = 0.4;
  mgr.save_best(*m, nullptr, b);
  EXPECT_DOUBLE_EQ(read_checkpoint_meta(dir + "/best.ckpt").best_map, 0.4);
  EXPECT_EQ(mgr.list().size(), 2u);  // best.ckpt is not a periodic checkpoint
}

}  // namespace
}  // namespace dtcl::train
