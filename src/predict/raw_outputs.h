// The raw network outputs of one frame, for number-by-number comparison with
// another implementation of the same model (MapTR's PyTorch code):
//  - raw_predictions_json: the final decoder layer for every query, before
//    any top-k: scores [Q][C] (sigmoid) and pts [Q][P][2] in metres in the
//    model frame (`dtcl infer --raw-out`);
//  - write_raw_detail: .npy files of the image-neck features, the BEV
//    features and every decoder layer's scores and points, with an
//    index.json of names, shapes and meanings (`dtcl infer --raw-detail`).
//
//   nlohmann::json j = raw_predictions_json(pred, cfg.data.pc_range);
//   write_raw_detail("raw/", model, batch.current, pred, cfg.data.pc_range);
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "data/batch.h"
#include "models/dtcl_mapper.h"
#include "models/map_predictions.h"

namespace dtcl::predict {

/// {"layer": L-1, "pc_range": [4], "scores": [Q][C], "pts": [Q][P][2]} of
/// sample `b`: one-to-one queries in query order, scores = sigmoid(logits),
/// pts = normalised points × (xmax − xmin, ymax − ymin) + (xmin, ymin).
nlohmann::json raw_predictions_json(const models::MapPredictions& pred,
                                    const std::vector<double>& pc_range, int64_t b = 0);

/// Writes into `dir` (created) for sample 0 of `frame`:
///   neck_<l>.npy   float32 [N, C, h_l, w_l] (model.neck on model.backbone, re-run here),
///   bev.npy        float32 [C, bev_h, bev_w] (row 0 = ymin),
///   bev_tokens.npy float32 [bev_h·bev_w, C] (the same values in MapTR's bev_embed order),
///   dec_<l>_scores.npy float32 [Q, C], dec_<l>_pts.npy float32 [Q, P, 2] metres,
///   index.json     {name: {"shape": [...], "what": "..."}}.
void write_raw_detail(const std::string& dir, models::DTCLMapper& model,
                      const data::FrameBatch& frame, const models::MapPredictions& pred,
                      const std::vector<double>& pc_range);

}  // namespace dtcl::predict
