// Mixed precision for one region of the forward, exception-safe: CUDA
// autocasts to float16 (MapTR's fp16), the CPU to bfloat16 (AVX-512 BF16's
// oneDNN kernels). The previous autocast state of the device is restored on
// leaving and the cast cache cleared.
//
//   {
//     const AutocastScope amp(images.device(), opts.autocast_backbone);
//     feats = neck->forward(backbone->forward(images));  // bf16 convolutions on a CPU
//   }
#pragma once

#include <ATen/autocast_mode.h>
#include <c10/core/Device.h>

namespace dtcl::models {

class AutocastScope {
 public:
  AutocastScope(const c10::Device& device, bool enabled)
      : enabled_(enabled), cpu_(device.is_cpu()) {
    if (!enabled_) return;
    if (cpu_) {
      was_on_ = at::autocast::is_cpu_enabled();
      old_dtype_ = at::autocast::get_autocast_cpu_dtype();
      at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
      at::autocast::set_cpu_enabled(true);
    } else {
      was_on_ = at::autocast::is_enabled();
      at::autocast::set_enabled(true);
    }
  }
  ~AutocastScope() {
    if (!enabled_) return;
    if (cpu_) {
      at::autocast::set_cpu_enabled(was_on_);
      at::autocast::set_autocast_cpu_dtype(old_dtype_);
    } else {
      at::autocast::set_enabled(was_on_);
    }
    if (!was_on_) at::autocast::clear_cache();
  }
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool enabled_, cpu_, was_on_ = false;
  at::ScalarType old_dtype_ = at::kBFloat16;
};

/// The dtype the CPU autocast runs convolutions in now, or `fallback` when
/// it is off (for code that calls oneDNN directly, which autocast does not see).
inline at::ScalarType cpu_autocast_dtype_or(at::ScalarType fallback) {
  return at::autocast::is_cpu_enabled() ? at::autocast::get_autocast_cpu_dtype() : fallback;
}

}  // namespace dtcl::models
