// 2-D convolution with a choice of algorithm for the 3×3 layers: oneDNN's
// direct kernels (what at::conv2d runs on a CPU) or its Winograd F(4×4, 3×3)
// kernels, which need about half the time for the ResNet and VPPSM 3×3
// convolutions here, forward and backward (docs/kernels.md §12). The same
// setting computes the weight gradient of the stride-2 3×3 layers (which
// Winograd does not cover) by oneDNN's direct kernel in its blocked layout,
// a third of the time of its NHWC kernel here.
//
//   {
//     const dtcl::ops::ConvAlgorithmScope algo(dtcl::ops::ConvAlgorithm::kWinograd);
//     y = dtcl::ops::conv2d(x, w, b, {1, 1}, {1, 1}, {1, 1}, 1);  // Winograd where it applies
//   }
//   y.sum().backward();  // the backward runs the algorithm its forward ran
//
// The algorithm is a per-thread setting, like autocast: a ConvAlgorithmScope
// holds it for the forward of a region (the training step's, from
// train.conv_algorithm); the autograd node records it, so the backward runs
// Winograd too wherever the forward did. Winograd runs when winograd_applies
// (float32 CPU tensors, a 3×3 kernel, stride 1, dilation 1, one group, both
// channel counts multiples of 16, padding 0 or 1) and oneDNN has a Winograd
// kernel for the shape on this CPU (AVX-512); the stride-2 path under the
// same rules with stride 2; every other convolution runs direct. Winograd
// computes the same convolution with other float rounding: about 1e-6
// relative against the direct result; the blocked weight gradient sums in
// another order (tests/ops/conv2d_test.cpp).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

namespace dtcl::ops {

enum class ConvAlgorithm {
  kDirect,    ///< oneDNN's direct convolution (at::mkldnn_convolution / at::conv2d)
  kWinograd,  ///< oneDNN's Winograd F(4×4, 3×3) for the 3×3 layers it covers
};

const char* to_string(ConvAlgorithm algorithm);

/// This thread's algorithm (kDirect unless a ConvAlgorithmScope is open).
ConvAlgorithm conv_algorithm();

/// Sets this thread's algorithm for its lifetime and restores the previous
/// one (exception-safe).
class ConvAlgorithmScope {
 public:
  explicit ConvAlgorithmScope(ConvAlgorithm algorithm);
  ~ConvAlgorithmScope();
  ConvAlgorithmScope(const ConvAlgorithmScope&) = delete;
  ConvAlgorithmScope& operator=(const ConvAlgorithmScope&) = delete;

 private:
  ConvAlgorithm previous_;
};

/// The shape rules of the Winograd path (the tensors' dtype, device and
/// geometry; not whether oneDNN has a kernel for them on this CPU).
bool winograd_applies(const at::Tensor& x, const at::Tensor& weight, at::IntArrayRef stride,
                      at::IntArrayRef padding, at::IntArrayRef dilation, int64_t groups);

/// True when oneDNN builds Winograd forward, backward-data and
/// backward-weights kernels for x [N, C, H, W] ⊛ weight [O, C, 3, 3] with
/// this padding on this CPU (asked once per shape, then cached).
bool winograd_available(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                        at::IntArrayRef padding);

/// The shape rules of the stride-2 path: winograd_applies' with stride 2.
bool blocked_weight_grad_applies(const at::Tensor& x, const at::Tensor& weight,
                                 at::IntArrayRef stride, at::IntArrayRef padding,
                                 at::IntArrayRef dilation, int64_t groups);

/// True when oneDNN builds the direct blocked-layout kernels of that path.
bool blocked_weight_grad_available(const at::Tensor& x, const at::Tensor& weight,
                                   const at::Tensor& bias, at::IntArrayRef stride,
                                   at::IntArrayRef padding);

/// Which path conv2d takes.
enum class ConvPath {
  kDirect,             ///< conv2d_direct
  kWinograd,           ///< conv2d_winograd
  kBlockedWeightGrad,  ///< conv2d_blocked_weight_grad
};

/// The path conv2d runs these arguments by on this thread: kDirect unless
/// its algorithm is kWinograd and the path's rules and kernels apply.
ConvPath conv_path(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                   at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                   int64_t groups);

/// x [N, C, H, W] ⊛ weight [O, C, kH, kW] (+ bias [O] or undefined) →
/// [N, O, H', W'] in x's memory format (channels-last stays channels-last),
/// by conv_path: on the direct path on a CPU
/// straight to oneDNN (at::mkldnn_convolution; at::conv2d would send
/// non-strided 1×1 convolutions to a slower path when one thread runs),
/// elsewhere at::conv2d.
at::Tensor conv2d(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                  at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                  int64_t groups);

/// The direct path of conv2d (the reference the Winograd path is tested
/// against).
at::Tensor conv2d_direct(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                         at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                         int64_t groups);

/// The Winograd path, differentiable in x, weight and bias; throws
/// (TORCH_CHECK) when winograd_applies or winograd_available is false.
at::Tensor conv2d_winograd(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                           at::IntArrayRef padding);

/// The stride-2 path: forward and input gradient exactly conv2d_direct's,
/// the weight and bias gradients by oneDNN's direct kernel in its blocked
/// layout (the same sums in another order). Throws (TORCH_CHECK) when
/// blocked_weight_grad_applies or _available is false.
at::Tensor conv2d_blocked_weight_grad(const at::Tensor& x, const at::Tensor& weight,
                                      const at::Tensor& bias, at::IntArrayRef stride,
                                      at::IntArrayRef padding);

}  // namespace dtcl::ops
