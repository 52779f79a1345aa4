// Runs the built dtcl binary with arguments and captures its exit code and
// output (stdout and stderr together), for the end-to-end CLI tests.
#pragma once

#include <sys/wait.h>

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <map>
#include <string>

#include "test_paths.h"

namespace dtcl::test {

struct RunResult {
  int code = -1;
  std::string output;  // stdout + stderr
};

/// `env`: "NAME=value ..." set for this run only ("" = none).
inline RunResult run_dtcl_env(const std::string& env, const std::string& args) {
  const std::string cmd = (env.empty() ? "" : "env " + env + " ") + std::string(DTCL_BINARY_DIR) +
                          "/bin/dtcl " + args + " 2>&1";
  RunResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline RunResult run_dtcl(const std::string& args) { return run_dtcl_env("", args); }

/// A 2-scene synthetic world (1 train + 1 val scene of 3 frames) written by
/// `dtcl synth` on the tiny base config, once per `tag` and test process;
/// its directory.
inline const std::string& tiny_cli_world(const std::string& tag) {
  static std::map<std::string, std::string> worlds;
  auto it = worlds.find(tag);
  if (it != worlds.end()) return it->second;
  const std::string d = make_temp_dir(tag);
  const auto r =
      run_dtcl("synth --out " + d + " --scenes 2 --frames 3 --seed 0 --threads 2 --quiet" +
               " --base-config " + source_dir() + "/configs/dtcl_tiny_synth.yaml");
  EXPECT_EQ(r.code, 0) << r.output;
  return worlds[tag] = d;
}

}  // namespace dtcl::test
