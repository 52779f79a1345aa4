// The kernel workloads at real-config shapes and the fast-vs-reference
// timing loop behind `dtcl bench --kernels`.
#include "kernels/kernel_bench.h"

#include <ATen/Parallel.h>

#include <cmath>
#include <cstdio>
#include <ostream>

#include "core/stopwatch.h"
#include "ops/bernoulli.h"
#include "ops/bev_pool.h"
#include "ops/chunked_attention.h"
#include "ops/conv2d.h"
#include "ops/gkt_sample.h"
#include "ops/linear.h"
#include "ops/ms_deform_attn.h"
#include "ops/polyline_raster.h"
#include "ops/soft_union.h"

namespace dtcl::ops {
namespace {

/// Backward of sum(out · r) for a fixed r; returns out detached.
at::Tensor forward_backward(const at::Tensor& out, const at::Tensor& r) {
  (out * r).sum().backward();
  return out.detach();
}

at::Tensor leaf(const at::Tensor& t) { return t.set_requires_grad(true); }

std::function<at::Tensor(KernelImpl)> msda_workload(int64_t B, int64_t Q, int64_t H, int64_t Dh,
                                                    int64_t hl, int64_t wl, int64_t P) {
  const at::Tensor value = leaf(at::randn({B, hl * wl, H, Dh}));
  const at::Tensor shapes = at::tensor({hl, wl}, at::kLong).view({1, 2});
  const at::Tensor starts = at::zeros({1}, at::kLong);
  // Reference points anywhere on the map plus offsets of a few cells.
  const at::Tensor loc = leaf(at::rand({B, Q, H, 1, P, 2}) * 1.1 - 0.05);
  const at::Tensor w = leaf(at::rand({B, Q, H, 1, P}).softmax(-1));
  const at::Tensor r = at::randn({B, Q, H * Dh});
  return [=](KernelImpl impl) {
    for (const auto& t : {value, loc, w}) t.mutable_grad().reset();
    return forward_backward(ms_deform_attn(value, shapes, starts, loc, w, impl), r);
  };
}

std::function<at::Tensor(KernelImpl)> gkt_workload() {
  const int64_t B = 6, Q = 20000, H = 4, Dh = 64, hf = 15, wf = 25;
  const at::Tensor value = leaf(at::randn({B, hf * wf, H, Dh}));
  const at::Tensor shapes = at::tensor({hf, wf}, at::kLong).view({1, 2});
  const at::Tensor starts = at::zeros({1}, at::kLong);
  const at::Tensor ref = at::rand({B, Q, H, 2}) * 1.2 - 0.1;
  const at::Tensor w = leaf(at::rand({B, Q, H, 1, 15}).softmax(-1));
  const at::Tensor r = at::randn({B, Q, H * Dh});
  return [=](KernelImpl impl) {
    for (const auto& t : {value, w}) t.mutable_grad().reset();
    return forward_backward(gkt_sample(value, shapes, starts, ref, w, {3, 5}, impl), r);
  };
}

/// Voxel coordinates of n frustum points on the 200 x 400 grid; about 10%
/// fall outside.
at::Tensor lss_coords(int64_t n) {
  return at::stack({at::randint(-10, 210, {n}, at::kLong), at::randint(-20, 420, {n}, at::kLong),
                    at::zeros({n}, at::kLong), at::zeros({n}, at::kLong)},
                   1);
}

std::function<at::Tensor(KernelImpl)> bev_pool_workload() {
  const int64_t N = 6 * 68 * 15 * 25, C = 256;
  const BevPoolGrid grid{1, 1, 200, 400};
  const at::Tensor feats = leaf(at::randn({N, C}));
  const at::Tensor coords = lss_coords(N);
  const at::Tensor r = at::randn({1, C, 1, 200, 400});
  return [=](KernelImpl impl) {
    feats.mutable_grad().reset();
    return forward_backward(bev_pool(feats, coords, grid, impl), r);
  };
}

std::function<at::Tensor(KernelImpl)> bev_pool_depth_workload() {
  const int64_t M = 6, D = 68, h = 15, w = 25, C = 256;
  const BevPoolGrid grid{1, 1, 200, 400};
  const at::Tensor depth = leaf(at::randn({M, D, h, w}).softmax(1));
  const at::Tensor context = leaf(at::randn({M, C, h, w}));
  const at::Tensor coords = lss_coords(M * D * h * w);
  const at::Tensor r = at::randn({1, C, 1, 200, 400});
  return [=](KernelImpl impl) {
    for (const auto& t : {depth, context}) t.mutable_grad().reset();
    return forward_backward(bev_pool_depth(depth, context, coords, grid, impl), r);
  };
}

std::function<at::Tensor(KernelImpl)> raster_workload() {
  const int64_t N = 50, P = 20;
  // Random walks of ~10 px steps starting inside the 400 x 200 canvas.
  const at::Tensor start = at::rand({N, 1, 2}) * at::tensor({200.0f, 400.0f});
  const at::Tensor steps = at::randn({N, P - 1, 2}) * 7.0f;
  const at::Tensor pts = leaf(at::cat({start, start + steps.cumsum(1)}, 1));
  const at::Tensor w = leaf(at::rand({N}));
  const PolylineRasterOptions opt{400, 200, 1.0, 3.0};
  const at::Tensor r = at::randn({N, 400, 200});
  return [=](KernelImpl impl) {
    for (const auto& t : {pts, w}) t.mutable_grad().reset();
    return forward_backward(polyline_raster(pts, w, opt, impl), r);
  };
}

std::function<at::Tensor(KernelImpl)> soft_union_workload() {
  // MCL's per-class union: 50 soft lines on 400 x 200, mostly background
  // (0), a few cells exactly on a line's centre (1).
  at::Tensor o = at::rand({50, 400, 200});
  o.masked_fill_(o < 0.9, 0.0f);
  o.masked_fill_(o > 0.995, 1.0f);
  const at::Tensor occ = leaf(o);
  const at::Tensor r = at::randn({400, 200});
  return [=](KernelImpl impl) {
    occ.mutable_grad().reset();
    return forward_backward(soft_union(occ, impl), r);
  };
}

std::function<at::Tensor(KernelImpl)> linear_workload(int64_t M, int64_t K, int64_t O) {
  const at::Tensor x = leaf(at::randn({M, K}));
  const at::Tensor w = leaf(at::randn({O, K}) * 0.05);
  const at::Tensor b = leaf(at::randn({O}));
  const at::Tensor r = at::randn({M, O});
  return [=](KernelImpl impl) {
    for (const auto& t : {x, w, b}) t.mutable_grad().reset();
    return forward_backward(linear(x, w, b, impl), r);
  };
}

/// Self-attention of BH = N·heads sequences of S queries with Dh = 32;
/// `hybrid_o2o` > 0 blocks attention between the first hybrid_o2o tokens and
/// the rest (the decoder's one-to-one / one-to-many groups).
std::function<at::Tensor(KernelImpl)> attention_workload(int64_t BH, int64_t S,
                                                         int64_t hybrid_o2o) {
  const int64_t Dh = 32;
  const at::Tensor q = leaf(at::randn({BH, S, Dh}) / std::sqrt(static_cast<double>(Dh)));
  const at::Tensor k = leaf(at::randn({BH, S, Dh}));
  const at::Tensor v = leaf(at::randn({BH, S, Dh}));
  at::Tensor blocked;
  if (hybrid_o2o > 0) {
    const at::Tensor group = at::arange(S, at::kLong) >= hybrid_o2o;
    blocked = group.unsqueeze(1) != group.unsqueeze(0);
  }
  const at::Tensor r = at::randn({BH, S, Dh});
  return [=](KernelImpl impl) {
    for (const auto& t : {q, k, v}) t.mutable_grad().reset();
    return forward_backward(chunked_attention(q, k, v, blocked, 0.0, true, impl), r);
  };
}

/// The decoder's attention dropout (p = 0.1) over BH x S x S weights, from
/// the same seed for both implementations (so their outputs are equal).
std::function<at::Tensor(KernelImpl)> dropout_workload(int64_t BH, int64_t S) {
  const at::Tensor x = leaf(at::rand({BH, S, S}));
  const at::Tensor r = at::randn({BH, S, S});
  return [=](KernelImpl impl) {
    x.mutable_grad().reset();
    at::manual_seed(7);
    return forward_backward(apply_dropout(x, 0.1, true, impl), r);
  };
}

/// One channels-last 3×3 layer of the ResNet-50 backbone (6 cameras), no
/// bias: the fast side runs ops::conv2d inside a Winograd scope (Winograd
/// at stride 1, the blocked weight gradient at stride 2), the reference
/// ops::conv2d_direct (what at::conv2d runs).
std::function<at::Tensor(KernelImpl)> conv3x3_workload(int64_t C, int64_t H, int64_t W,
                                                       int64_t stride) {
  const at::Tensor x =
      leaf(at::randn({6, C, H, W}).relu_().contiguous(at::MemoryFormat::ChannelsLast));
  const at::Tensor w = leaf(
      (at::randn({C, C, 3, 3}) / std::sqrt(9.0 * C)).contiguous(at::MemoryFormat::ChannelsLast));
  const std::vector<int64_t> s{stride, stride}, pad{1, 1}, one{1, 1};
  const at::Tensor r = at::randn({6, C, (H - 1) / stride + 1, (W - 1) / stride + 1});
  return [=](KernelImpl impl) {
    for (const auto& t : {x, w}) t.mutable_grad().reset();
    const ConvAlgorithmScope algo(impl == KernelImpl::kReference ? ConvAlgorithm::kDirect
                                                                 : ConvAlgorithm::kWinograd);
    return forward_backward(conv2d(x, w, at::Tensor(), s, pad, one, 1), r);
  };
}

double time_ms(const KernelWorkload& k, KernelImpl impl, int iters, at::Tensor* out) {
  *out = k.run(impl);  // warm-up
  const Stopwatch timer;
  for (int i = 0; i < iters; ++i) k.run(impl);
  return 1e3 * timer.seconds() / std::max(iters, 1);
}

}  // namespace

std::vector<std::string> kernel_benchmark_names() {
  return {"ms_deform_attn_decoder",   "ms_deform_attn_tsa", "ms_deform_attn_tsa_tiny",
          "gkt_sample_encoder",       "bev_pool_lss",       "bev_pool_points",
          "polyline_raster_mcl",      "soft_union_mcl",     "linear_bev",
          "linear_decoder",           "attention_joint",    "attention_inter_instance",
          "attention_intra_instance", "dropout_attention",  "conv3x3_layer3",
          "conv3x3_stride2_layer2"};
}

KernelWorkload::KernelWorkload(const std::string& name) : name_(name) {
  at::manual_seed(0);
  if (name == "ms_deform_attn_decoder") {
    shape_ = "B=1 Q=1000 H=8 Dh=32 L=1 (200x100) P=4";
    run_ = msda_workload(1, 1000, 8, 32, 200, 100, 4);
  } else if (name == "ms_deform_attn_tsa") {
    shape_ = "B=2 Q=20000 H=8 Dh=32 L=1 (200x100) P=4";
    run_ = msda_workload(2, 20000, 8, 32, 200, 100, 4);
  } else if (name == "ms_deform_attn_tsa_tiny") {
    // dtcl_tiny_synth's temporal self-attention: two samples, each with the
    // current and the previous BEV stacked, Dh = 64 / 8.
    shape_ = "B=4 Q=1250 H=8 Dh=8 L=1 (50x25) P=4";
    run_ = msda_workload(4, 1250, 8, 8, 50, 25, 4);
  } else if (name == "gkt_sample_encoder") {
    shape_ = "B=6 cams Q=20000 H=4 Dh=64 L=1 (15x25) K=3x5";
    run_ = gkt_workload();
  } else if (name == "bev_pool_lss") {
    shape_ = "depth 6x68x15x25, context 6x256x15x25, grid 200x400";
    run_ = bev_pool_depth_workload();
  } else if (name == "bev_pool_points") {
    shape_ = "N=6x68x15x25 C=256 grid 200x400";
    run_ = bev_pool_workload();
  } else if (name == "polyline_raster_mcl") {
    shape_ = "N=50 P=20 canvas 400x200 sigma=1";
    run_ = raster_workload();
  } else if (name == "soft_union_mcl") {
    shape_ = "N=50 canvas 400x200, 10% lit, 0.5% exactly 1";
    run_ = soft_union_workload();
  } else if (name == "linear_bev") {
    shape_ = "x [20000, 256] (200x100 BEV queries) -> 256";
    run_ = linear_workload(20000, 256, 256);
  } else if (name == "linear_decoder") {
    shape_ = "x [1000, 256] (50 instances x 20 points) -> 512";
    run_ = linear_workload(1000, 256, 512);
  } else if (name == "attention_joint") {
    // MapTR's joint self-attention over 50 x 20 point queries, 8 heads.
    shape_ = "BH=8 S=1000 Dh=32 (50 x 20 joint queries)";
    run_ = attention_workload(8, 1000, 0);
  } else if (name == "attention_inter_instance") {
    // MapTRv2's inter-instance attention: one sequence of 50 + 300 instances
    // per point index, the hybrid groups blocked from each other.
    shape_ = "BH=20x8 S=350 Dh=32, hybrid mask 50 | 300";
    run_ = attention_workload(160, 350, 50);
  } else if (name == "attention_intra_instance") {
    shape_ = "BH=350x8 S=20 Dh=32 (points of one instance)";
    run_ = attention_workload(2800, 20, 0);
  } else if (name == "conv3x3_layer3") {
    shape_ = "[6, 256, 30, 50] * [256, 256, 3, 3], stride 1, channels-last";
    run_ = conv3x3_workload(256, 30, 50, 1);
  } else if (name == "conv3x3_stride2_layer2") {
    shape_ = "[6, 128, 120, 200] * [128, 128, 3, 3], stride 2, channels-last";
    run_ = conv3x3_workload(128, 120, 200, 2);
  } else if (name == "dropout_attention") {
    shape_ = "[160, 350, 350] attention weights, p = 0.1";
    run_ = dropout_workload(160, 350);
  } else {
    TORCH_CHECK(false, "KernelWorkload: unknown kernel ", name);
  }
}

at::Tensor KernelWorkload::run(KernelImpl impl) const { return run_(impl); }

void run_kernel_benchmarks(std::ostream& out, int iters) {
  out << "kernels (float32, CPU, " << at::get_num_threads()
      << " threads, forward+backward, mean of " << iters << " runs after 1 warm-up):\n";
  for (const std::string& name : kernel_benchmark_names()) {
    const KernelWorkload k(name);
    at::Tensor fast_out, ref_out;
    const double fast = time_ms(k, KernelImpl::kFast, iters, &fast_out);
    const double ref = time_ms(k, KernelImpl::kReference, iters, &ref_out);
    const double diff = (fast_out - ref_out).abs().max().item<double>();
    char line[256];
    std::snprintf(line, sizeof(line),
                  "%s: fast %.1f ms, reference %.1f ms, speedup %.1fx, max|diff| %.1e",
                  name.c_str(), fast, ref, ref / fast, diff);
    out << line << '\n' << std::flush;
  }
}

}  // namespace dtcl::ops
