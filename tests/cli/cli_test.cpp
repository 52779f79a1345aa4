// End-to-end tests of the dtcl binary: help texts, exit codes, error format,
// and that every shipped config resolves.
#include <gtest/gtest.h>

#include <filesystem>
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

}  // namespace
