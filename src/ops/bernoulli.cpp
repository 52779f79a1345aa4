// Bernoulli draws in blocks from the default generator's mt19937 state, and
// the dropout built on them (bernoulli.h).
#include "ops/bernoulli.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <ATen/core/MT19937RNGEngine.h>
#include <ATen/record_function.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <mutex>
#include <vector>

namespace dtcl::ops {
namespace {

constexpr const char* kOp = "bernoulli_fill";
constexpr int kN = at::MERSENNE_STATE_N;  // 624
constexpr int kM = at::MERSENNE_STATE_M;  // 397
constexpr uint32_t kMatrixA = 0x9908b0df, kUpper = 0x80000000, kLower = 0x7fffffff;

inline uint32_t twist(uint32_t u, uint32_t v) {
  return (((u & kUpper) | (v & kLower)) >> 1) ^ ((v & 1) ? kMatrixA : 0);
}

/// The state refresh of at::mt19937 (MT19937RNGEngine.h), the same words.
void next_state(at::mt19937_data_pod& s) {
  uint32_t* p = s.state_.data();
  for (int i = 0; i < kN - kM; ++i) p[i] = p[i + kM] ^ twist(p[i], p[i + 1]);
  for (int i = kN - kM; i < kN - 1; ++i) p[i] = p[i + kM - kN] ^ twist(p[i], p[i + 1]);
  p[kN - 1] = p[kM - 1] ^ twist(p[kN - 1], p[0]);
  s.left_ = kN;
  s.next_ = 0;
}

inline uint32_t temper(uint32_t y) {
  y ^= (y >> 11);
  y ^= (y << 7) & 0x9d2c5680;
  y ^= (y << 15) & 0xefc60000;
  y ^= (y >> 18);
  return y;
}

/// The next `count` outputs of the engine whose state is `s` (advanced as
/// `count` calls of at::mt19937::operator() would): each call decrements
/// left_, refreshes the state when it reaches 0, then reads state_[next_++].
void draw_words(at::mt19937_data_pod& s, uint32_t* out, int64_t count) {
  while (count > 0) {
    if (s.left_ == 1) {  // this call refreshes the state, then reads word 0
      next_state(s);
      out[0] = temper(s.state_[0]);
      s.next_ = 1;
      ++out;
      --count;
      continue;
    }
    const int64_t k = std::min<int64_t>(count, s.left_ - 1);
    const uint32_t* src = s.state_.data() + s.next_;
    for (int64_t i = 0; i < k; ++i) out[i] = temper(src[i]);
    s.next_ += static_cast<uint32_t>(k);
    s.left_ -= static_cast<int>(k);
    out += k;
    count -= k;
  }
}

/// Elements per block: two words each.
constexpr int64_t kBlock = 8192;

/// One draw of bernoulli_distribution<double>(p): the generator's random64()
/// (first word high, second low), its low 53 bits as u = bits · 2⁻⁵³, u < p.
/// u < p ⇔ bits < p · 2⁵³ exactly (a power-of-two scaling).
template <typename T>
void fill_block(const uint32_t* w, int64_t n, double threshold, T* out) {
  for (int64_t i = 0; i < n; ++i) {
    const uint64_t bits = (static_cast<uint64_t>(w[2 * i] & 0x1fffff) << 32) | w[2 * i + 1];
    out[i] = static_cast<T>(static_cast<double>(bits) < threshold);
  }
}

template <typename T>
void fill_from_generator(T* out, int64_t n, double p) {
  auto* gen = at::get_generator_or_default<at::CPUGeneratorImpl>(
      c10::nullopt, at::detail::getDefaultCPUGenerator());
  std::lock_guard<std::mutex> lock(gen->mutex_);
  at::mt19937 engine = gen->engine();
  at::mt19937_data_pod s = engine.data();
  const double threshold = p * 9007199254740992.0;  // p · 2⁵³
  std::vector<uint32_t> words(static_cast<size_t>(2 * kBlock));
  for (int64_t b = 0; b < n; b += kBlock) {
    const int64_t m = std::min(kBlock, n - b);
    draw_words(s, words.data(), 2 * m);
    fill_block(words.data(), m, threshold, out + b);
  }
  engine.set_data(s);
  gen->set_engine(engine);
}

bool fast_fill_applies(const at::Tensor& t, KernelImpl impl) {
  return use_fast_kernel(impl, t, kOp) && t.is_contiguous() &&
         (t.scalar_type() == at::kFloat || t.scalar_type() == at::kBool);
}

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

/// y = x · keep · scale; the 1-byte keep mask is what backward needs.
struct DropoutFunction : torch::autograd::Function<DropoutFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& keep,
                            double scale) {
    ctx->save_for_backward({keep});
    ctx->saved_data["scale"] = scale;
    return apply_mask(x, keep, static_cast<float>(scale));
  }
  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const at::Tensor keep = ctx->get_saved_variables()[0];
    const float scale = static_cast<float>(ctx->saved_data["scale"].toDouble());
    return {apply_mask(grad_outputs[0].contiguous(), keep, scale), at::Tensor(), at::Tensor()};
  }

  /// x[i] · (keep[i] ? scale : 0): the product at::dropout forms, x times
  /// its noise tensor (0 or 1 / (1 − p) in float).
  static at::Tensor apply_mask(const at::Tensor& x, const at::Tensor& keep, float scale) {
    at::Tensor y = at::empty_like(x);
    const float* px = x.data_ptr<float>();
    const bool* pk = keep.data_ptr<bool>();
    float* py = y.data_ptr<float>();
    at::parallel_for(0, x.numel(), 16384, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) py[i] = px[i] * (pk[i] ? scale : 0.0f);
    });
    return y;
  }
};

}  // namespace

void bernoulli_fill(at::Tensor& t, double p, KernelImpl impl) {
  TORCH_CHECK(p >= 0 && p <= 1, kOp, ": expected p in [0, 1], got ", p);
  if (!fast_fill_applies(t, impl)) {
    t.bernoulli_(p);
    return;
  }
  RECORD_FUNCTION("dtcl::bernoulli_fill", std::vector<c10::IValue>({t}));
  if (t.scalar_type() == at::kBool) {
    fill_from_generator(t.data_ptr<bool>(), t.numel(), p);
  } else {
    fill_from_generator(t.data_ptr<float>(), t.numel(), p);
  }
}

at::Tensor apply_dropout(const at::Tensor& x, double p, bool training, KernelImpl impl) {
  TORCH_CHECK(p >= 0 && p <= 1, "apply_dropout: expected p in [0, 1], got ", p);
  if (!training || p == 0 || x.numel() == 0) return x;
  if (p == 1 || !use_fast_kernel(impl, x, "dropout") || x.scalar_type() != at::kFloat ||
      !x.is_contiguous()) {
    return at::dropout(x, p, training);
  }
  at::Tensor keep = at::empty(x.sizes(), x.options().dtype(at::kBool));
  bernoulli_fill(keep, 1.0 - p);
  // at::dropout's noise.div_(1 − p) divides 1 by (1 − p) in float.
  const float scale = 1.0f / static_cast<float>(1.0 - p);
  return DropoutFunction::apply(x, keep, static_cast<double>(scale));
}

}  // namespace dtcl::ops
