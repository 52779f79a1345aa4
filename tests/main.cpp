// The project's gtest main: fixed seed, intra-op threads from DTCL_THREADS
// (default: all cores), and *_CUDA tests filtered out where CUDA is absent.
#include <gtest/gtest.h>
#include <torch/cuda.h>
#include <torch/utils.h>

#include <cstdlib>
#include <string>

#include "core/log.h"
#include "core/threads.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (!torch::cuda::is_available()) {
    std::string filter = ::testing::GTEST_FLAG(filter);
    filter += (filter.find('-') == std::string::npos ? "-" : ":");
    filter += "*_CUDA*:*CUDA_*";
    ::testing::GTEST_FLAG(filter) = filter;
  }
  const char* t = std::getenv("DTCL_THREADS");
  dtcl::configure_threads(t ? std::atoi(t) : 0);
  torch::manual_seed(0);
  dtcl::log::set_level(dtcl::log::Level::kWarn);
  return RUN_ALL_TESTS();
}
