// Runs the built dtcl binary with arguments and captures its exit code and
// output (stdout and stderr together), for the end-to-end CLI tests.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace dtcl::test {

struct RunResult {
  int code = -1;
  std::string output;  // stdout + stderr
};

inline RunResult run_dtcl(const std::string& args) {
  const std::string cmd = std::string(DTCL_BINARY_DIR) + "/bin/dtcl " + args + " 2>&1";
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

}  // namespace dtcl::test
