// kernel_bench: the workload registry behind `dtcl bench --kernels` (the
// workloads themselves run at real shapes in bench/ops, not here).
#include <gtest/gtest.h>

#include <set>

#include "kernels/kernel_bench.h"
#include "test_paths.h"

namespace dtcl::ops {
namespace {

TEST(KernelBench, NamesAreUniqueAndCoverEveryKernel) {
  const auto names = kernel_benchmark_names();
  const std::set<std::string> unique(names.begin(), names.end());
  EXPECT_EQ(unique.size(), names.size());
  for (const char* prefix : {"ms_deform_attn", "gkt_sample", "bev_pool", "polyline_raster",
                             "soft_union", "linear", "attention", "dropout", "conv3x3"}) {
    bool found = false;
    for (const auto& n : names) found = found || n.rfind(prefix, 0) == 0;
    EXPECT_TRUE(found) << prefix;
  }
}

TEST(KernelBench, UnknownWorkloadIsRejected) {
  DTCL_EXPECT_THROW_TYPE_CONTAINS(KernelWorkload w("ms_deform_attn_nope"), c10::Error,
                                  "KernelWorkload: unknown kernel ms_deform_attn_nope");
}

TEST(KernelBench, ImplNamesPrint) {
  EXPECT_STREQ(to_string(KernelImpl::kAuto), "auto");
  EXPECT_STREQ(to_string(KernelImpl::kFast), "fast");
  EXPECT_STREQ(to_string(KernelImpl::kReference), "reference");
}

}  // namespace
}  // namespace dtcl::ops
