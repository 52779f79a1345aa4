#include "models/inference_mode.h"

#include "core/cpu_features.h"
#include "core/error.h"

namespace dtcl::models {

Precision parse_precision(const std::string& text, const std::string& where) {
  if (text == "fp32") return Precision::kFp32;
  if (text == "bf16") return Precision::kBf16;
  DTCL_FAIL(ErrorKind::kUsage, where, "expected fp32 or bf16, got '", text, "'");
}

const char* to_string(Precision p) { return p == Precision::kBf16 ? "bf16" : "fp32"; }

std::string describe(const InferenceOptions& o) {
  std::string s = o.fold_batchnorm ? "BN folded" : "BN unfolded";
  if (o.fold_batchnorm) s += o.channels_last ? ", channels-last" : ", NCHW";
  return s + ", " + to_string(o.precision);
}

void prepare_inference(DTCLMapperImpl& model, const InferenceOptions& o,
                       const c10::Device& device) {
  const bool bf16 = o.precision == Precision::kBf16;
  DTCL_CHECK(!bf16 || o.fold_batchnorm, ErrorKind::kUsage, "--precision",
             "bf16 runs the folded backbone; it cannot be combined with --no-fold");
  if (bf16 && device.is_cpu()) require_cpu_bf16("--precision");
  model.eval();
  // Idempotent: a model prepared before (bench --variants reuses one) first
  // goes back to its unfolded convolutions.
  model.backbone->unfold_batchnorm();
  if (model.vppsm) model.vppsm->trunk->unfold_batchnorm();
  if (!o.fold_batchnorm) return;
  FoldOptions f;
  f.channels_last = o.channels_last;
  f.dtype = bf16 ? torch::kBFloat16 : torch::kFloat;
  model.backbone->fold_batchnorm(f);
  if (model.vppsm) {
    f.dtype = torch::kFloat;  // the BEV trunk stays float32
    model.vppsm->trunk->fold_batchnorm(f);
  }
}

}  // namespace dtcl::models
