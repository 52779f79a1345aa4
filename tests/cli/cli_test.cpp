// End-to-end tests of the dtcl binary: help texts, exit codes, error format,
// and that every shipped config resolves.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <string>

#include "run_dtcl.h"
#include "test_paths.h"

namespace {

using dtcl::test::run_dtcl;

TEST(Cli, HelpListsEverySubcommand) {
  const auto r = run_dtcl("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* c : {"synth", "prepare", "gt", "train", "eval", "infer", "vis", "bench",
                        "ablate", "demo", "config", "inspect", "plot"}) {
    EXPECT_NE(r.output.find(std::string("\n  ") + c + " "), std::string::npos) << c;
  }
}

TEST(Cli, TrainHelpListsItsOptions) {
  const auto r = run_dtcl("train --help");
  EXPECT_EQ(r.code, 0);
  for (const char* o : {"CONFIG", "--work-dir", "--set", "--resume", "--device", "--nproc"}) {
    EXPECT_NE(r.output.find(o), std::string::npos) << o;
  }
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* c : {"synth", "prepare", "gt", "train", "eval", "infer", "vis", "bench",
                        "ablate", "demo", "config", "inspect", "plot"}) {
    const auto r = run_dtcl(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c << ": " << r.output;
    EXPECT_EQ(r.output.rfind(std::string("usage: dtcl ") + c, 0), 0u) << r.output;
  }
}

TEST(Cli, UnknownCommandAndOptionAreUsageErrors) {
  auto r = run_dtcl("trian");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.output, "error: unknown command 'trian'; run 'dtcl --help'\n");
  r = run_dtcl("config --sett a=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.output,
            "error: --sett: unknown option for 'dtcl config' (did you mean --set?); see dtcl "
            "config --help\n");
}

TEST(Cli, ConfigErrorsArePrintedWithKeyAndExitOne) {
  const std::string cfg = dtcl::test::source_dir() + "/configs/dtcl_b_nusc.yaml";
  auto r = run_dtcl("config " + cfg + " --set model.num_qeries=3");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.output,
            "error: --set model.num_qeries: unknown key (did you mean model.num_queries?)\n");
  r = run_dtcl("config " + cfg + " --set train.epochs=abc");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.output, "error: train.epochs: expected an integer, got 'abc'\n");
}

// A real config without its ImageNet file stops before any work (no data
// read, no work dir), saying where to get it and how to train from scratch.
TEST(Cli, TrainWithoutTheImageNetFileStopsFirst) {
  const std::string cfg = dtcl::test::source_dir() + "/configs/dtcl_b_nusc.yaml";
  const std::string empty = dtcl::test::make_temp_dir("no_weights");
  const std::string work = empty + "/work";
  auto r = dtcl::test::run_dtcl_env(
      "-u DTCL_WEIGHTS", "train " + cfg + " --set data.root=/nonexistent --work-dir " + work);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("error: model.backbone.pretrained: ImageNet weights "
                          "'weights/resnet50-0676ba61.pth' not found"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("--set model.backbone.pretrained=none"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(work));
  // $DTCL_WEIGHTS is where weights/ files are looked up.
  const auto env = dtcl::test::run_dtcl_env(
      "DTCL_WEIGHTS=" + empty, "train " + cfg + " --set data.root=/nonexistent --work-dir " + work);
  EXPECT_NE(env.output.find("'" + empty + "/resnet50-0676ba61.pth' not found"), std::string::npos)
      << env.output;
  // Training from scratch on purpose gets past the check (and fails on the data).
  r = run_dtcl("train " + cfg +
               " --set data.root=/nonexistent --set model.backbone.pretrained=none"
               " --work-dir " +
               work);
  EXPECT_EQ(r.output.find("model.backbone.pretrained"), std::string::npos) << r.output;
}

TEST(Cli, ConfigOverrideChangesValueAndHash) {
  const std::string cfg = dtcl::test::source_dir() + "/configs/dtcl_b_nusc.yaml";
  const auto a = run_dtcl("config " + cfg);
  const auto b = run_dtcl("config " + cfg + " --set train.epochs=3");
  ASSERT_EQ(a.code, 0) << a.output;
  ASSERT_EQ(b.code, 0) << b.output;
  EXPECT_NE(b.output.find("epochs: 3\n"), std::string::npos);
  EXPECT_NE(a.output.substr(0, 32), b.output.substr(0, 32));  // "# config hash ..." differs
}

TEST(Cli, EveryShippedConfigResolves) {
  namespace fs = std::filesystem;
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dtcl::test::source_dir() + "/configs")) {
    const std::string p = e.path().string();
    if (e.path().extension() != ".yaml") continue;
    // _base_ fragments and ablation grids are not complete experiment configs.
    if (p.find("/_base_/") != std::string::npos || p.find("/ablation/") != std::string::npos) {
      continue;
    }
    const auto r = run_dtcl("config " + p);
    EXPECT_EQ(r.code, 0) << p << ":\n" << r.output;
    ++n;
  }
  EXPECT_GE(n, 1);
}

TEST(Cli, BenchParamsOnlyPrintsCountsWithoutAForward) {
  const std::string cfg = dtcl::test::source_dir() + "/configs/dtcl_tiny_synth.yaml";
  const auto r = run_dtcl("bench " + cfg + " --params-only");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::regex line(R"(^dtcl_tiny_synth: parameters (\d+) \((\d+) trainable\)\n$)");
  std::smatch m;
  ASSERT_TRUE(std::regex_match(r.output, m, line)) << r.output;
  const long long total = std::stoll(m[1]), trainable = std::stoll(m[2]);
  EXPECT_GT(trainable, 0);
  EXPECT_LE(trainable, total);
  EXPECT_EQ(r.output.find("latency"), std::string::npos);
}

}  // namespace
