// The Winograd path of ops::conv2d: oneDNN's F(4×4, 3×3) convolution
// primitives (forward, backward data, backward weights) called directly,
// since ATen's convolution always asks oneDNN for its direct algorithm.
//
// Per shape a Plan holds the three primitive descriptors, created with
// format `any` so that oneDNN picks its blocked layouts (nChw16c
// activations, blocked weights), and their primitives; plans are cached for
// the process. A call reorders the tensors it is given (NCHW or NHWC
// activations, OIHW or OHWI weights) into the primitive's layouts, runs it
// with its scratchpad, and reorders the result back into the input's layout;
// the copies and scratchpads live in the calling thread's workspace (so that
// concurrent calls on other threads share no buffer).
#include <ATen/ATen.h>
#include <ATen/record_function.h>
#include <torch/csrc/autograd/custom_function.h>

#include <dnnl.hpp>

#include <map>
#include <memory>
#include <mutex>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "core/huge_pages.h"
#include "ops/conv2d.h"

namespace dtcl::ops {
namespace {

using dnnl::memory;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

dnnl::engine& cpu_engine() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

/// The geometry a plan is built for: stride 1 plans Winograd, stride 2
/// oneDNN's direct kernels in their blocked layouts.
struct PlanKey {
  int64_t n, c, h, w, o, pad_h, pad_w, stride;
  bool bias;
  bool operator<(const PlanKey& b) const {
    return std::tie(n, c, h, w, o, pad_h, pad_w, stride, bias) <
           std::tie(b.n, b.c, b.h, b.w, b.o, b.pad_h, b.pad_w, b.stride, b.bias);
  }
};

PlanKey plan_key(const at::Tensor& x, const at::Tensor& weight, bool bias, at::IntArrayRef padding,
                 int64_t stride = 1) {
  return {x.size(0),  x.size(1),  x.size(2), x.size(3), weight.size(0),
          padding[0], padding[1], stride,    bias};
}

struct Plan {
  dnnl::convolution_forward::primitive_desc forward_pd;
  dnnl::convolution_backward_data::primitive_desc data_pd;
  dnnl::convolution_backward_weights::primitive_desc weights_pd;
  dnnl::convolution_forward forward;
  dnnl::convolution_backward_data data;
  dnnl::convolution_backward_weights weights;
};

memory::desc any_f32(const memory::dims& dims) {
  return memory::desc(dims, memory::data_type::f32, memory::format_tag::any);
}

/// The three primitives of a 3×3 layer (Winograd for stride 1, direct for
/// stride 2), or null when oneDNN has no such kernel for one of them on
/// this CPU.
std::shared_ptr<const Plan> make_plan(const PlanKey& k) {
  const memory::dims src{k.n, k.c, k.h, k.w}, wei{k.o, k.c, 3, 3},
      dst{k.n, k.o, (k.h + 2 * k.pad_h - 3) / k.stride + 1, (k.w + 2 * k.pad_w - 3) / k.stride + 1},
      strides{k.stride, k.stride}, pad{k.pad_h, k.pad_w};
  const memory::desc bias(memory::dims{k.o}, memory::data_type::f32, memory::format_tag::a);
  const memory::desc no_bias;
  const auto alg =
      k.stride == 1 ? dnnl::algorithm::convolution_winograd : dnnl::algorithm::convolution_direct;
  dnnl::primitive_attr attr;
  attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
  auto& eng = cpu_engine();
  try {
    const dnnl::convolution_forward::desc fd(dnnl::prop_kind::forward_training, alg, any_f32(src),
                                             any_f32(wei), k.bias ? bias : no_bias, any_f32(dst),
                                             strides, pad, pad);
    dnnl::convolution_forward::primitive_desc fpd(fd, attr, eng, /*allow_empty=*/true);
    if (fpd.get(/*allow_empty=*/true) == nullptr) return nullptr;
    const dnnl::convolution_backward_data::desc dd(alg, any_f32(src), any_f32(wei), any_f32(dst),
                                                   strides, pad, pad);
    dnnl::convolution_backward_data::primitive_desc dpd(dd, attr, eng, fpd, true);
    if (dpd.get(true) == nullptr) return nullptr;
    const dnnl::convolution_backward_weights::desc wd(
        alg, any_f32(src), any_f32(wei), k.bias ? bias : no_bias, any_f32(dst), strides, pad, pad);
    dnnl::convolution_backward_weights::primitive_desc wpd(wd, attr, eng, fpd, true);
    if (wpd.get(true) == nullptr) return nullptr;
    return std::make_shared<const Plan>(Plan{fpd, dpd, wpd, dnnl::convolution_forward(fpd),
                                             dnnl::convolution_backward_data(dpd),
                                             dnnl::convolution_backward_weights(wpd)});
  } catch (const dnnl::error&) {
    return nullptr;
  }
}

std::shared_ptr<const Plan> plan_for(const PlanKey& key) {
  static std::mutex mu;
  static std::map<PlanKey, std::shared_ptr<const Plan>> plans;
  const std::lock_guard<std::mutex> lock(mu);
  auto it = plans.find(key);
  if (it == plans.end()) it = plans.emplace(key, make_plan(key)).first;
  return it->second;
}

at::MemoryFormat format_of(const at::Tensor& t) {
  return t.is_contiguous() ? at::MemoryFormat::Contiguous : at::MemoryFormat::ChannelsLast;
}

/// A float32 4-D tensor in its order: contiguous (abcd) or channels-last
/// (acdb); anything else is made contiguous first by the callers.
memory::desc user_desc(const at::Tensor& t) {
  const memory::dims dims(t.sizes().begin(), t.sizes().end());
  return memory::desc(dims, memory::data_type::f32,
                      t.is_contiguous() ? memory::format_tag::abcd : memory::format_tag::acdb);
}

memory wrap(const at::Tensor& t, const memory::desc& d) {
  return memory(d, cpu_engine(), t.data_ptr());
}

/// The calling thread's reusable buffers for the blocked copies and the
/// scratchpads: buffer i of a call takes slot base + i, grown to the largest
/// size it was asked for and kept for the thread's lifetime. Fresh multi-MB
/// allocations each call cost page faults on first touch (for DTCLMapper-l's
/// 400 × 200 LSS layers, ~0.1 s a step); reused ones are warm, and a slot
/// asks for 2 MiB pages (where the system's THP mode allows it).
struct Workspace {
  std::vector<at::Tensor> slots;
  size_t in_use = 0;  ///< slots held by the calls alive on this thread
};

Workspace& thread_workspace() {
  thread_local Workspace ws;
  return ws;
}

/// One primitive call: its stream and its slots of the thread's workspace
/// (released when it ends; a call made while another is alive takes the
/// slots after the other's).
class Call {
 public:
  Call() : stream_(cpu_engine()), base_(thread_workspace().in_use) {}
  ~Call() { thread_workspace().in_use = base_; }
  Call(const Call&) = delete;
  Call& operator=(const Call&) = delete;

  /// `t` as a memory in layout `want` (itself, or a reordered copy).
  memory input(const at::Tensor& t, const memory::desc& want) {
    const memory::desc have = user_desc(t);
    memory user = wrap(t, have);
    if (have == want) return user;
    memory m = buffer(want);
    dnnl::reorder(user, m).execute(stream_, user, m);
    return m;
  }

  /// Where a primitive writes a result of layout `produced` that belongs in
  /// `t`: t itself, or a buffer copied into t by finish().
  memory output(const at::Tensor& t, const memory::desc& produced) {
    const memory::desc have = user_desc(t);
    memory user = wrap(t, have);
    if (have == produced) return user;
    memory m = buffer(produced);
    pending_.emplace_back(m, user);
    return m;
  }

  memory buffer(const memory::desc& d) {
    const auto bytes = static_cast<int64_t>(d.get_size());
    Workspace& ws = thread_workspace();
    if (ws.in_use == ws.slots.size()) ws.slots.emplace_back();
    at::Tensor& slot = ws.slots[ws.in_use++];
    if (!slot.defined() || slot.numel() < bytes) {
      slot = at::Tensor();  // free the smaller one first
      slot = at::empty({bytes}, at::TensorOptions().dtype(at::kByte));
      advise_huge_pages(slot.data_ptr(), static_cast<size_t>(bytes));
    }
    return memory(d, cpu_engine(), slot.data_ptr());
  }

  template <class Primitive, class Pd>
  void run(const Primitive& p, const Pd& pd, std::unordered_map<int, memory> args) {
    args.emplace(DNNL_ARG_SCRATCHPAD, buffer(pd.scratchpad_desc()));
    p.execute(stream_, args);
  }

  /// Copies the buffered outputs into their tensors and waits.
  void finish() {
    for (auto& [from, to] : pending_) dnnl::reorder(from, to).execute(stream_, from, to);
    stream_.wait();
  }

 private:
  dnnl::stream stream_;
  size_t base_;
  std::vector<std::pair<memory, memory>> pending_;
};

at::Tensor forward_winograd(const Plan& p, const at::Tensor& x, const at::Tensor& w,
                            const at::Tensor& b) {
  const auto dst = p.forward_pd.dst_desc().dims();
  at::Tensor y =
      at::empty({dst[0], dst[1], dst[2], dst[3]}, x.options().memory_format(format_of(x)));
  Call call;
  std::unordered_map<int, memory> args{
      {DNNL_ARG_SRC, call.input(x, p.forward_pd.src_desc())},
      {DNNL_ARG_WEIGHTS, call.input(w, p.forward_pd.weights_desc())},
      {DNNL_ARG_DST, call.output(y, p.forward_pd.dst_desc())}};
  if (b.defined()) args.emplace(DNNL_ARG_BIAS, wrap(b, p.forward_pd.bias_desc()));
  call.run(p.forward, p.forward_pd, std::move(args));
  call.finish();
  return y;
}

/// x and w in a layout user_desc describes, b contiguous.
std::tuple<at::Tensor, at::Tensor, at::Tensor> prepared(const at::Tensor& x, const at::Tensor& w,
                                                        const at::Tensor& b) {
  const auto ready = [](const at::Tensor& t) {
    return t.is_contiguous() || t.is_contiguous(at::MemoryFormat::ChannelsLast) ? t
                                                                                : t.contiguous();
  };
  return {ready(x), ready(w), b.defined() ? b.contiguous() : b};
}

/// What both autograd functions keep for backward.
struct SavedConv {
  at::Tensor x, w;
  bool has_bias;
  std::vector<int64_t> stride, padding;
};

void save_conv(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& w, bool has_bias,
               const std::vector<int64_t>& stride, const std::vector<int64_t>& padding) {
  ctx->save_for_backward({x, w});
  ctx->saved_data["bias"] = has_bias;
  ctx->saved_data["stride"] = stride;
  ctx->saved_data["padding"] = padding;
}

SavedConv saved_conv(AutogradContext* ctx) {
  const auto saved = ctx->get_saved_variables();
  return {saved[0], saved[1], ctx->saved_data["bias"].toBool(),
          ctx->saved_data["stride"].toIntVector(), ctx->saved_data["padding"].toIntVector()};
}

/// d/dw (in w's layout) and d/db ([O], or undefined without a bias) by the
/// plan's backward-weights primitive, from x and the incoming gradient
/// already in the primitive's diff_dst layout.
std::pair<at::Tensor, at::Tensor> weight_grads(Call& call, const Plan& p, const at::Tensor& x,
                                               const at::Tensor& w, bool has_bias,
                                               const memory& diff_dst) {
  at::Tensor gw = at::empty_like(w, w.options().memory_format(format_of(w)));
  at::Tensor gb;
  std::unordered_map<int, memory> args{
      {DNNL_ARG_SRC, call.input(x, p.weights_pd.src_desc())},
      {DNNL_ARG_DIFF_DST, diff_dst},
      {DNNL_ARG_DIFF_WEIGHTS, call.output(gw, p.weights_pd.diff_weights_desc())}};
  if (has_bias) {
    gb = at::empty({w.size(0)}, w.options());
    args.emplace(DNNL_ARG_DIFF_BIAS, wrap(gb, p.weights_pd.diff_bias_desc()));
  }
  call.run(p.weights, p.weights_pd, std::move(args));
  return {gw, gb};
}

struct WinogradConvFunction : torch::autograd::Function<WinogradConvFunction> {
  /// b: the bias, or an empty tensor for none (apply takes no undefined
  /// tensors).
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& w,
                            const at::Tensor& b, std::vector<int64_t> padding) {
    const bool has_bias = b.numel() > 0;
    const auto plan = plan_for(plan_key(x, w, has_bias, padding));
    save_conv(ctx, x, w, has_bias, {1, 1}, padding);
    return forward_winograd(*plan, x, w, has_bias ? b : at::Tensor());
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    RECORD_FUNCTION("dtcl::conv2d_winograd_backward", std::vector<c10::IValue>());
    const SavedConv sc = saved_conv(ctx);
    const at::Tensor &x = sc.x, &w = sc.w;
    const bool has_bias = sc.has_bias;
    const auto plan = plan_for(plan_key(x, w, has_bias, sc.padding));
    const Plan& p = *plan;
    const at::Tensor g = grads[0].contiguous(format_of(x));
    at::Tensor gx, gw, gb;
    Call call;
    // The incoming gradient in the layout of each backward primitive: one
    // reorder when both take the same.
    memory diff_dst = call.input(g, p.data_pd.diff_dst_desc());
    const auto diff_dst_as = [&](const memory::desc& want) {
      return diff_dst.get_desc() == want ? diff_dst : call.input(g, want);
    };
    if (ctx->needs_input_grad(0)) {
      gx = at::empty_like(x, x.options().memory_format(format_of(x)));
      call.run(p.data, p.data_pd,
               {{DNNL_ARG_DIFF_DST, diff_dst},
                {DNNL_ARG_WEIGHTS, call.input(w, p.data_pd.weights_desc())},
                {DNNL_ARG_DIFF_SRC, call.output(gx, p.data_pd.diff_src_desc())}});
    }
    if (ctx->needs_input_grad(1) || (has_bias && ctx->needs_input_grad(2))) {
      std::tie(gw, gb) =
          weight_grads(call, p, x, w, has_bias, diff_dst_as(p.weights_pd.diff_dst_desc()));
    }
    call.finish();
    if (!ctx->needs_input_grad(1)) gw = at::Tensor();
    return {gx, gw, gb, at::Tensor()};
  }
};

/// A stride-2 3×3 layer: forward and input gradient by ATen's oneDNN
/// convolution (NHWC for a channels-last input), the weight gradient by
/// the plan's direct primitive in oneDNN's blocked layout, which takes
/// about a third of the time of its NHWC kernel for these shapes here.
struct BlockedWeightGradConvFunction : torch::autograd::Function<BlockedWeightGradConvFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& w,
                            const at::Tensor& b, std::vector<int64_t> stride,
                            std::vector<int64_t> padding) {
    const bool has_bias = b.numel() > 0;
    save_conv(ctx, x, w, has_bias, stride, padding);
    return at::mkldnn_convolution(x, w, has_bias ? b : at::Tensor(), padding, stride, {1, 1}, 1);
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    RECORD_FUNCTION("dtcl::conv2d_blocked_weight_grad_backward", std::vector<c10::IValue>());
    const SavedConv sc = saved_conv(ctx);
    const at::Tensor &x = sc.x, &w = sc.w;
    const bool has_bias = sc.has_bias;
    const std::vector<int64_t>&stride = sc.stride, &padding = sc.padding;
    const at::Tensor g = grads[0].contiguous(format_of(x));
    at::Tensor gx, gw, gb;
    if (ctx->needs_input_grad(0)) {
      gx = std::get<0>(at::convolution_backward(g, x, w, c10::nullopt, stride, padding, {1, 1},
                                                /*transposed=*/false, {0, 0}, 1,
                                                {true, false, false}));
    }
    if (ctx->needs_input_grad(1) || (has_bias && ctx->needs_input_grad(2))) {
      const auto plan = plan_for(plan_key(x, w, has_bias, padding, stride[0]));
      Call call;
      std::tie(gw, gb) = weight_grads(call, *plan, x, w, has_bias,
                                      call.input(g, plan->weights_pd.diff_dst_desc()));
      call.finish();
    }
    if (!ctx->needs_input_grad(1)) gw = at::Tensor();
    return {gx, gw, gb, at::Tensor(), at::Tensor()};
  }
};

}  // namespace

bool winograd_available(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                        at::IntArrayRef padding) {
  return plan_for(plan_key(x, weight, bias.defined(), padding)) != nullptr;
}

bool blocked_weight_grad_available(const at::Tensor& x, const at::Tensor& weight,
                                   const at::Tensor& bias, at::IntArrayRef stride,
                                   at::IntArrayRef padding) {
  return plan_for(plan_key(x, weight, bias.defined(), padding, stride[0])) != nullptr;
}

at::Tensor conv2d_blocked_weight_grad(const at::Tensor& x_in, const at::Tensor& w_in,
                                      const at::Tensor& b_in, at::IntArrayRef stride,
                                      at::IntArrayRef padding) {
  TORCH_CHECK(blocked_weight_grad_applies(x_in, w_in, stride, padding, {1, 1}, 1) &&
                  blocked_weight_grad_available(x_in, w_in, b_in, stride, padding),
              "ops::conv2d_blocked_weight_grad: expected float32 CPU x [N, C, H, W] and weight "
              "[O, C, 3, 3] with C and O multiples of 16, stride 2 and padding 0 or 1, got x ",
              x_in.sizes(), " ", x_in.scalar_type(), ", weight ", w_in.sizes(), ", stride ", stride,
              ", padding ", padding);
  const auto [x, w, b] = prepared(x_in, w_in, b_in);
  const bool grad =
      at::GradMode::is_enabled() && (w.requires_grad() || (b.defined() && b.requires_grad()));
  if (!grad) return at::mkldnn_convolution(x, w, b, padding, stride, {1, 1}, 1);
  return BlockedWeightGradConvFunction::apply(x, w, b.defined() ? b : at::empty({0}, w.options()),
                                              stride.vec(), padding.vec());
}

at::Tensor conv2d_winograd(const at::Tensor& x_in, const at::Tensor& w_in, const at::Tensor& b_in,
                           at::IntArrayRef padding) {
  TORCH_CHECK(winograd_applies(x_in, w_in, {1, 1}, padding, {1, 1}, 1),
              "ops::conv2d_winograd: expected float32 CPU x [N, C, H, W] and weight [O, C, 3, 3] "
              "with C and O multiples of 16 and padding 0 or 1, got x ",
              x_in.sizes(), " ", x_in.scalar_type(), ", weight ", w_in.sizes(), ", padding ",
              padding);
  TORCH_CHECK(!b_in.defined() || (b_in.dim() == 1 && b_in.size(0) == w_in.size(0) &&
                                  b_in.scalar_type() == at::kFloat && b_in.is_cpu()),
              "ops::conv2d_winograd: expected a float32 CPU bias [", w_in.size(0), "], got ",
              b_in.sizes());
  TORCH_CHECK(winograd_available(x_in, w_in, b_in, padding),
              "ops::conv2d_winograd: oneDNN has no Winograd kernel for x ", x_in.sizes(),
              ", weight ", w_in.sizes(), " on this CPU (it needs AVX-512)");
  RECORD_FUNCTION("dtcl::conv2d_winograd", std::vector<c10::IValue>({x_in, w_in}));
  const auto [x, w, b] = prepared(x_in, w_in, b_in);
  const bool grad = at::GradMode::is_enabled() &&
                    (x.requires_grad() || w.requires_grad() || (b.defined() && b.requires_grad()));
  if (!grad) {
    return forward_winograd(*plan_for(plan_key(x, w, b.defined(), padding)), x, w, b);
  }
  return WinogradConvFunction::apply(x, w, b.defined() ? b : at::empty({0}, w.options()),
                                     padding.vec());
}

}  // namespace dtcl::ops
