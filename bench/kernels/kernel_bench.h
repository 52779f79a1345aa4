// Benchmarks of the fast CPU kernels against their pure-ATen references at
// the shapes of the real configs (forward + backward, float32, CPU).
//
//   dtcl::ops::run_kernel_benchmarks(std::cout, /*iters=*/5);
//   // ms_deform_attn_decoder: fast 3.1 ms, reference 40.2 ms, speedup 13.0x, max|diff| 4.8e-07
//
// `dtcl bench --kernels` prints these lines; bench/ops (Google Benchmark)
// times the same workloads one by one.
#pragma once

#include <ATen/core/Tensor.h>

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// One kernel at its benchmark shape: the inputs are built once (seeded), and
/// run() does one forward and one backward pass.
class KernelWorkload {
 public:
  /// `name` is one of kernel_benchmark_names(); throws (TORCH_CHECK) otherwise.
  explicit KernelWorkload(const std::string& name);

  /// Forward + backward (upstream gradient fixed); returns the detached output.
  at::Tensor run(KernelImpl impl) const;

  const std::string& name() const { return name_; }
  /// The shape in words, e.g. "B=1 Q=1000 H=8 Dh=32 L=1 (200x100) P=4".
  const std::string& shape() const { return shape_; }

 private:
  std::string name_, shape_;
  std::function<at::Tensor(KernelImpl)> run_;
};

/// The benchmarked kernels, in print order:
/// ms_deform_attn_decoder (B=1, 1000 queries, 8 heads x 32 ch, one 200x100
/// level, 4 points), ms_deform_attn_tsa (the encoder's temporal
/// self-attention: 2 x 20000 BEV queries on the 200x100 BEV),
/// gkt_sample_encoder (6 cameras x 20000 BEV queries, 4 anchors x 64 ch,
/// 15x25 features, 3x5 taps), bev_pool_lss (bev_pool_depth: depth
/// 6x68x15x25 times context 6x256x15x25 into 200x400, LSS's lift-splat),
/// bev_pool_points (bev_pool of the same 6x68x15x25 points as an explicit
/// [N, 256] feature tensor), polyline_raster_mcl (50 polylines x 20 points on
/// 400x200), soft_union_mcl (the union of 50 such 400x200 occupancies),
/// linear_bev / linear_decoder, attention_joint (chunked_attention over
/// MapTR's 50 x 20 joint queries, 8 heads x 32 ch), attention_inter_instance
/// (MapTRv2's 350 instances per point index with the hybrid mask) and
/// attention_intra_instance (20 points per instance), dropout_attention
/// (apply_dropout, p = 0.1, over the inter-instance attention's
/// [160, 350, 350] weights).
std::vector<std::string> kernel_benchmark_names();

/// For every kernel: one warm-up run per implementation, then `iters` timed
/// forward+backward runs each; prints one line per kernel:
/// "<kernel>: fast X ms, reference Y ms, speedup N.Nx, max|diff| E"
/// (mean times; E = max |fast − reference| over the forward output).
void run_kernel_benchmarks(std::ostream& out, int iters);

}  // namespace dtcl::ops
