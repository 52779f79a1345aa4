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
#include <cmath>
#include <cstdint>
#include <mutex>
#include <vector>

#include "core/cpu_features.h"

namespace dtcl::ops {
namespace {

constexpr const char* kOp = "bernoulli_fill";
constexpr int64_t kN = at::MERSENNE_STATE_N;  // 624
constexpr int64_t kM = at::MERSENNE_STATE_M;  // 397
constexpr uint32_t kMatrixA = 0x9908b0df, kUpper = 0x80000000, kLower = 0x7fffffff;

/// Elements per chunk, two words each: the word buffer stays in L2.
constexpr int64_t kChunk = 32768;

// The two loops, inlined into one AVX2 and one baseline x86-64 copy each
// (picked once at run time; elsewhere only the baseline exists).

/// x[j] = x[j − 227] ^ twist(x[j − 624], x[j − 623]) for j in [from, to): the
/// state refresh of at::mt19937 (MT19937RNGEngine.h) as one linear
/// recurrence over the engine's output sequence. Its shortest dependence is
/// 227 words, so it vectorises.
inline __attribute__((always_inline)) void extend_words(uint32_t* x, int64_t from, int64_t to) {
  for (int64_t j = from; j < to; ++j) {
    const uint32_t u = x[j - kN], v = x[j - kN + 1];
    x[j] = x[j - (kN - kM)] ^ (((u & kUpper) | (v & kLower)) >> 1) ^ ((v & 1u) ? kMatrixA : 0u);
  }
}

inline __attribute__((always_inline)) uint32_t temper(uint32_t y) {
  y ^= (y >> 11);
  y ^= (y << 7) & 0x9d2c5680;
  y ^= (y << 15) & 0xefc60000;
  y ^= (y >> 18);
  return y;
}

/// One draw of bernoulli_distribution<double>(p) per element: the
/// generator's random64() (first word high, second low), its low 53 bits
/// `bits` as u = bits · 2⁻⁵³, and u < p. With T = ⌈p · 2⁵³⌉ (exact in double)
/// u < p ⇔ bits < T, compared as two 32-bit halves.
template <typename T>
inline __attribute__((always_inline)) void fill_words(const uint32_t* __restrict__ w, int64_t n,
                                                      uint32_t t_hi, uint32_t t_lo,
                                                      T* __restrict__ out) {
  for (int64_t i = 0; i < n; ++i) {
    const uint32_t hi = temper(w[2 * i]) & 0x1fffffu, lo = temper(w[2 * i + 1]);
    out[i] = static_cast<T>((hi < t_hi) | ((hi == t_hi) & (lo < t_lo)));
  }
}

#if defined(__x86_64__)
__attribute__((target("avx2"))) void extend_avx2(uint32_t* x, int64_t from, int64_t to) {
  extend_words(x, from, to);
}
template <typename T>
__attribute__((target("avx2"))) void fill_avx2(const uint32_t* w, int64_t n, uint32_t t_hi,
                                               uint32_t t_lo, T* out) {
  fill_words(w, n, t_hi, t_lo, out);
}
#endif

void extend(uint32_t* x, int64_t from, int64_t to) {
#if defined(__x86_64__)
  if (cpu_has_avx2_fma()) return extend_avx2(x, from, to);
#endif
  extend_words(x, from, to);
}

template <typename T>
void fill(const uint32_t* w, int64_t n, uint32_t t_hi, uint32_t t_lo, T* out) {
#if defined(__x86_64__)
  if (cpu_has_avx2_fma()) return fill_avx2(w, n, t_hi, t_lo, out);
#endif
  fill_words(w, n, t_hi, t_lo, out);
}

/// Fills out[0, n) from the default generator and advances its state as n
/// calls of random64() (2n calls of at::mt19937::operator()) would.
///
/// The engine keeps a window S of 624 words of its output sequence x; a call
/// decrements left_, refreshes the window to the next 624 words when left_
/// reaches 0, and returns temper(state_[next_++]). So the unread words of S
/// are its last left_ − 1, and every later word follows from the recurrence
/// (extend_words). Here x is laid out linearly in `buf` (buf[i] = x[base + i],
/// x's index 0 being S's first word), generated a chunk at a time by one
/// thread and tempered and compared by all; at the end the window holding
/// the last word read is written back with its next_ and left_.
template <typename T>
void fill_from_generator(T* out, int64_t n, double p) {
  auto* gen = at::get_generator_or_default<at::CPUGeneratorImpl>(
      c10::nullopt, at::detail::getDefaultCPUGenerator());
  std::lock_guard<std::mutex> lock(gen->mutex_);
  at::mt19937 engine = gen->engine();
  at::mt19937_data_pod s = engine.data();
  const auto t = static_cast<uint64_t>(std::ceil(p * 9007199254740992.0));  // ⌈p · 2⁵³⌉
  const auto t_hi = static_cast<uint32_t>(t >> 32), t_lo = static_cast<uint32_t>(t);

  std::vector<uint32_t> buf(static_cast<size_t>(kN + 2 * kChunk + kN));
  std::copy(s.state_.begin(), s.state_.end(), buf.begin());
  int64_t base = 0, valid = kN;
  int64_t pos = kN - (s.left_ - 1);  // the next word to read
  for (int64_t b = 0; b < n; b += kChunk) {
    const int64_t m = std::min(kChunk, n - b);
    if (pos + 2 * m > valid) {
      extend(buf.data(), valid, pos + 2 * m);
      valid = pos + 2 * m;
    }
    const uint32_t* w = buf.data() + pos;
    at::parallel_for(0, m, 4096, [&](int64_t begin, int64_t end) {
      fill(w + 2 * begin, end - begin, t_hi, t_lo, out + b + begin);
    });
    pos += 2 * m;
    if (valid > kN && pos == valid) {  // keep the last 624 words for the recurrence
      std::copy(buf.begin() + (valid - kN), buf.begin() + valid, buf.begin());
      base += valid - kN;
      pos = valid = kN;
    }
  }

  const int64_t read_end = base + pos;  // x's index after the last word read
  if (read_end <= kN) {                 // every word came from S
    s.next_ += static_cast<uint32_t>(2 * n);
    s.left_ -= static_cast<int>(2 * n);
  } else {
    const int64_t window = (read_end - 1) / kN * kN;  // x's index of the new S
    if (window + kN - base > valid) extend(buf.data(), valid, window + kN - base);
    std::copy(buf.begin() + (window - base), buf.begin() + (window - base + kN), s.state_.begin());
    s.next_ = static_cast<uint32_t>(read_end - window);
    s.left_ = static_cast<int>(kN + 1 - s.next_);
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
