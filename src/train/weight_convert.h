// Importing a MapTR / MapTRv2 checkpoint into our model (`dtcl
// convert-weights`): every source tensor goes through the rules of
// train/maptr_weight_map.h onto a parameter or buffer of a model built from
// a config, and the result is written as a dtcl checkpoint (with a fresh
// optimiser state, so `dtcl train --resume` fine-tunes from it).
//
//   auto src = models::read_state_dict("maptr_tiny_r50_24e.pth");
//   auto model = models::build_model(rc.config.model, data::model_data_spec(rc.config.data));
//   ConvertReport r = convert_weights(src, SourceFormat::kMapTR, rc.config.model, *model, {});
//   write_converted_checkpoint("maptr_tiny.ckpt", model, rc, r, "maptr_tiny_r50_24e.pth", argv);
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "models/dtcl_mapper.h"
#include "models/model_config.h"
#include "train/experiment_config.h"
#include "train/maptr_weight_map.h"

namespace dtcl::train {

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

/// Writes `model` as a dtcl checkpoint at `path` (iteration 0, the resolved
/// config and its hash, an AdamW state of the config's parameter groups,
/// and {"converted_from": {path, format, copied, dropped, waived}} in the
/// metadata's `extra`). `dtcl eval`, `infer` and `train --resume` accept it.
void write_converted_checkpoint(const std::string& path, models::DTCLMapper& model,
                                const ResolvedConfig& rc, const ConvertReport& report,
                                const std::string& source_path, SourceFormat format,
                                const std::string& command_line);

}  // namespace dtcl::train
