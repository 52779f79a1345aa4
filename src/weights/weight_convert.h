// Importing a MapTR / MapTRv2 checkpoint into our model (`dtcl
// convert-weights`): every source tensor goes through the rules of
// weights/maptr_weight_map.h onto a parameter or buffer of a model built from
// a config, and the result is written as a dtcl checkpoint (with a fresh
// optimiser state, so `dtcl train --resume` fine-tunes from it).
//
//   auto src = models::read_state_dict("maptr_tiny_r50_24e.pth");
//   auto model = models::build_model(rc.config.model, data::model_data_spec(rc.config.data));
//   ConvertReport r = convert_weights(src, SourceFormat::kMapTR, rc.config.model, *model, {});
//   train::write_converted_checkpoint("maptr_tiny.ckpt", model, rc, r, ...);  //
//   train/converted_checkpoint.h
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "models/dtcl_mapper.h"
#include "models/model_config.h"
#include "weights/maptr_weight_map.h"

namespace dtcl::weights {

/// What a conversion did. `problems` lists, one line each and by key name,
/// every shape mismatch, unmapped source key, source mapped twice and
/// unfilled target; `waived` the problems that an allow-missing pattern
/// accepted.
struct ConvertReport {
  int64_t copied = 0;                ///< target tensors filled
  std::vector<std::string> dropped;  ///< source keys with a kDrop rule
  std::vector<std::string> problems;
  std::vector<std::string> waived;
};

/// `*`-glob match (any run of characters), as --allow-missing uses it.
bool glob_match(const std::string& pattern, const std::string& text);

/// Applies the rules of `format` to `source`, copying into the parameters
/// and buffers of `model` (built from `model_cfg`). A problem whose key (the
/// source key for an unmapped source or a shape mismatch, the target key for
/// an unfilled target) matches one of `allow_missing` is waived: the target
/// keeps its initial value. Throws dtcl::Error(kData, `source_name`) listing
/// every problem that is not waived; nothing is reported half-done.
ConvertReport convert_weights(const std::map<std::string, torch::Tensor>& source,
                              SourceFormat format, const models::ModelConfig& model_cfg,
                              torch::nn::Module& model,
                              const std::vector<std::string>& allow_missing,
                              const std::string& source_name = "source checkpoint");

/// Rows MapTR allocates for its level embeddings (num_feature_levels = 4);
/// a kLeadingRows target keeps the first rows.
constexpr int64_t kMapTRLevelEmbedRows = 4;

/// A tensor of ours (a parameter, or its gradient) in the layout of the
/// source tensor that `rule` maps onto it: the inverse of the conversion's
/// transform (kLeadingRows pads zero rows up to kMapTRLevelEmbedRows, the tap
/// and camera-column orders are permuted back). kConvBiasIntoBn targets a
/// BatchNorm statistic, not a parameter: its source (a conv bias before that
/// BatchNorm) has no counterpart of ours, so the result is zeros of `ours`'s
/// shape. Throws dtcl::Error(kRuntime) for a kDrop rule.
torch::Tensor to_source_layout(const WeightRule& rule, const torch::Tensor& ours,
                               const models::ModelConfig& model_cfg);

}  // namespace dtcl::weights
