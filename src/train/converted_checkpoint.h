// A converted MapTR / MapTRv2 model written as a dtcl checkpoint (the last
// step of `dtcl convert-weights`, weights/weight_convert.h).
//
//   auto r = weights::convert_weights(src, weights::SourceFormat::kMapTR, cfg.model, *model, {});
//   train::write_converted_checkpoint("maptr_tiny.ckpt", model, rc, r, src_path, format, argv);
#pragma once

#include <string>

#include "models/dtcl_mapper.h"
#include "train/experiment_config.h"
#include "weights/weight_convert.h"

namespace dtcl::train {

/// Writes `model` as a dtcl checkpoint at `path` (iteration 0, the resolved
/// config and its hash, an AdamW state of the config's parameter groups,
/// and {"converted_from": {path, format, copied, dropped, waived}} in the
/// metadata's `extra`). `dtcl eval`, `infer` and `train --resume` accept it.
void write_converted_checkpoint(const std::string& path, models::DTCLMapper& model,
                                const ResolvedConfig& rc, const weights::ConvertReport& report,
                                const std::string& source_path, weights::SourceFormat format,
                                const std::string& command_line);

}  // namespace dtcl::train
