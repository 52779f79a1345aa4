// 2-D convolution with a choice of algorithm for the 3×3 layers: oneDNN's
// direct kernels (what at::conv2d runs on a CPU) or its Winograd F(4×4, 3×3)
// kernels, which need about half the time for the ResNet and VPPSM 3×3
// convolutions here, forward and backward (docs/kernels.md §12).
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
// kernel for the shape on this CPU (AVX-512); every other convolution runs
// direct. Winograd computes the same convolution with other float rounding:
// about 1e-6 relative against the direct result (tests/ops/conv2d_test.cpp).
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

/// True when conv2d runs these arguments by Winograd on this thread: its
/// algorithm is kWinograd, winograd_applies and winograd_available.
bool runs_winograd(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                   at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                   int64_t groups);

/// x [N, C, H, W] ⊛ weight [O, C, kH, kW] (+ bias [O] or undefined) →
/// [N, O, H', W'] in x's memory format (channels-last stays channels-last),
/// by this thread's algorithm where it applies, else direct: on a CPU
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

}  // namespace dtcl::ops
