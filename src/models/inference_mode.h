// The inference path of a DTCLMapper: eval mode, frozen BatchNorm folded
// into the convolutions (models/fold_batchnorm.h), channels-last activations
// where oneDNN runs them faster, and an opt-in bfloat16 image backbone.
// dtcl eval / infer / bench call prepare_inference after loading the
// weights and moving the model to its device.
//
//   InferenceOptions o;                       // fold on, fp32
//   o.precision = parse_precision("bf16", "--precision");
//   prepare_inference(*model, o, device);
//   auto pred = model->forward(frame, {});
#pragma once

#include <c10/core/Device.h>

#include <string>

#include "models/dtcl_mapper.h"

namespace dtcl::models {

enum class Precision {
  kFp32,  ///< float32 everywhere (default)
  kBf16,  ///< image backbone in bfloat16 (AVX-512 BF16 CPUs, or CUDA); the rest float32
};

/// "fp32" or "bf16"; anything else throws dtcl::Error(kUsage) naming `where`.
Precision parse_precision(const std::string& text, const std::string& where);
const char* to_string(Precision p);

struct InferenceOptions {
  /// Fold every BatchNorm of the image backbone and the VPPSM trunk into
  /// its convolution.
  bool fold_batchnorm = true;
  /// Run the folded backbone in channels-last order.
  bool channels_last = true;
  Precision precision = Precision::kFp32;
};

/// "fold on, channels-last, fp32" and the like.
std::string describe(const InferenceOptions& o);

/// Puts `model` in eval mode and applies `o`. bf16 needs the fold (the
/// folded weights are what run in bf16) and, on the CPU, a CPU with
/// avx512_bf16; otherwise throws dtcl::Error(kUsage, "--precision").
/// model->train() undoes the fold.
void prepare_inference(DTCLMapperImpl& model, const InferenceOptions& o, const c10::Device& device);

}  // namespace dtcl::models
