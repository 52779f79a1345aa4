// Criterion — assembles DTCLMapper's training loss from the configured terms.
//
// Inputs: the current frame's MapPredictions (with gradient), optionally the
// history frame's MapPredictions (computed by the trainer under no-grad with
// the same model), and the Batch (targets, history targets, ego motion,
// LiDAR depth). Output: a typed LossTerms with every weighted term and their
// sum, each checked to be finite (a non-finite term throws dtcl::Error
// (kRuntime) naming it).
//
//   losses::CriterionOptions opt;
//   opt.loss = cfg.loss;                               // the `loss:` section
//   opt.range = {pc[0], pc[1], pc[2], pc[3]};          // data.pc_range
//   opt.num_classes = cfg.data.classes.size();
//   opt.reduce_num_pos = [&](double n) { return all_reduce_mean(n); };  // DDP
//   losses::Criterion criterion(opt);
//   models::MapPredictions hist;
//   { torch::NoGradGuard g; hist = model->forward(batch.history[0]); }
//   auto terms = criterion(pred, &hist, batch);
//   terms.total.backward();
//   terms.for_each([&](const std::string& name, const at::Tensor& v) { log(name, v); });
//
// Terms and their log names (a term is present when its switch is on and
// its inputs exist, otherwise undefined and not logged):
//   loss_cls, loss_pts, loss_dir         final decoder layer (λ1, λ2, λ3 × layer weight)
//   d<l>.loss_cls / _pts / _dir          auxiliary decoder layer l
//   o2m.loss_cls ..., o2m.d<l>.loss_...  one-to-many branch (× one2many.weight)
//   loss_ins_var, loss_ins_dist          VPPSM discriminative (λc, λd)
//   loss_seg                             VPPSM semantic CE
//   loss_cst                             AIFCL (λa); needs history predictions
//   loss_mo                              MCL (λb); needs history predictions
//   loss_depth                           LSS depth BCE; needs pred.depth and batch depth
#pragma once

#include <ATen/ATen.h>

#include <functional>
#include <string>
#include <vector>

#include "data/batch.h"
#include "losses/aifcl_loss.h"
#include "losses/detection_loss.h"
#include "losses/loss_config.h"
#include "losses/map_matcher.h"
#include "losses/mcl_loss.h"
#include "models/map_predictions.h"

namespace dtcl::losses {

struct CriterionOptions {
  LossConfig loss;
  PointRange range;          ///< data.pc_range
  int64_t num_classes = 3;
  /// Maps this process's positive count to the global mean (DDP all-reduce);
  /// empty = identity. The result is clamped to >= 1 before use.
  std::function<double(double)> reduce_num_pos;
};

/// The weighted loss terms of one step; each a float32 scalar or undefined.
struct LossTerms {
  std::vector<DetectionTerms> layers;      ///< index = decoder layer, last = final
  std::vector<DetectionTerms> o2m_layers;  ///< one-to-many branch, same indexing
  at::Tensor ins_var, ins_dist, seg;       ///< VPPSM
  at::Tensor cst;                          ///< AIFCL
  at::Tensor mo;                           ///< MCL
  at::Tensor depth;                        ///< LSS depth
  at::Tensor total;                        ///< sum of every defined term
  double num_pos = 0;                      ///< normaliser used (after reduce, >= 1)
  /// The one-to-one matching of every decoder layer: matches[l][b].
  std::vector<std::vector<Match>> matches;

  /// Calls fn(name, value) for every defined term (not `total`), in a fixed order.
  void for_each(const std::function<void(const std::string&, const at::Tensor&)>& fn) const;
};

class Criterion {
 public:
  /// Throws dtcl::Error(kConfig) when the MCL canvas does not cover the range
  /// at its resolution ("loss.mcl.canvas").
  explicit Criterion(CriterionOptions opt);

  /// history may be null (AIFCL and MCL then contribute nothing). Throws
  /// dtcl::Error(kRuntime, <term name>) when a term is not finite, and
  /// dtcl::Error(kConfig, "loss.layer_weights") when its size is not L.
  LossTerms operator()(const models::MapPredictions& pred,
                       const models::MapPredictions* history,
                       const data::Batch& batch);

  /// The AIFCL negative bank kept across steps (loss.aifcl.memory_bank).
  AifclMemory& memory() { return memory_; }
  const CriterionOptions& options() const { return opt_; }
  const OccupancyGrid& occupancy_grid() const { return grid_; }

 private:
  std::vector<DetectionTerms> detection_layers(const at::Tensor& cls, const at::Tensor& pts,
                                               const std::vector<NormalizedTargets>& gts,
                                               double weight,
                                               std::vector<std::vector<Match>>* matches_out,
                                               double* num_pos_out) const;
  CriterionOptions opt_;
  OccupancyGrid grid_;
  AifclMemory memory_;
};

}  // namespace dtcl::losses
