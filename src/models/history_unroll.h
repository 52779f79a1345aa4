// The forward of a batch with its history frames: the temporal-fusion
// baselines feed each frame's BEV to the next (oldest first), and the
// temporal losses (AIFCL, MCL) read the history frames' predictions.
//
//   std::vector<models::MapPredictions> hist;
//   models::MapPredictions p = models::forward_with_history(model, batch, &hist, {});
#pragma once

#include <vector>

#include "data/batch.h"
#include "models/dtcl_mapper.h"

namespace dtcl::models {

/// The model's predictions for the current frame of `batch` (in the model's
/// mode, with `current_opts`). History frames are forwarded only when
/// something reads them: a temporal-fusion model or a caller that asks for
/// their predictions (`history_out`: (*history_out)[k] = batch.history[k]'s
/// predictions). They run as MapTR runs them: eval mode (the model's mode
/// restored after), no gradient, no one-to-many queries. `history_out` null
/// = not wanted.
MapPredictions forward_with_history(DTCLMapper& model, const data::Batch& batch,
                                    std::vector<MapPredictions>* history_out,
                                    const ForwardOptions& current_opts = {});

}  // namespace dtcl::models
