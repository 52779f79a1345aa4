// Criterion — DTCLMapper's training loss as a list of loss terms, one per
// switched-on `loss:` section (losses/loss_terms.h). The list is built once
// from a config that ExperimentConfig::validate has checked (train/
// method_rules.h: every term on has its model output and data), so at
// forward time a term never decides the method by whether a tensor happens
// to exist: a missing input is an error naming the term.
//
// Inputs: the current frame's MapPredictions (with gradient), the history
// frames' MapPredictions (history[k] = batch.history[k], the frame k+1 steps
// back, forwarded in eval mode under no-grad; empty when no term consumes
// history) and the Batch (targets, history targets, ego motion, LiDAR depth).
// Output: a typed LossTerms with every weighted term and their sum. A term
// that is not finite is reported in LossTerms::non_finite (the trainer's
// guard skips that step), not thrown.
//
//   losses::CriterionOptions opt;
//   opt.loss = cfg.loss;                               // the `loss:` section
//   opt.range = Range2d::from_pc_range(cfg.data.pc_range);
//   opt.num_classes = cfg.data.classes.size();
//   opt.reduce_num_pos = [&](double n) { return all_reduce_mean(n); };  // DDP
//   losses::Criterion criterion(opt);
//   auto terms = criterion(pred, history_preds, batch);
//   if (terms.non_finite.empty()) terms.total.backward();
//
// Terms and their log names:
//   loss_cls, loss_pts, loss_dir         final decoder layer (λ1, λ2, λ3 × layer weight)
//   d<l>.loss_cls / _pts / _dir          auxiliary decoder layer l
//   o2m.loss_cls ..., o2m.d<l>.loss_...  one-to-many branch (× one2many.weight)
//   loss_ins_var, loss_ins_dist          VPPSM discriminative (λc, λd) on Map_inst and H_w(Map_inst)
//   o2m.loss_ins_var, o2m.loss_ins_dist  the same on the one-to-many instance maps
//   loss_vppsm_seg                       VPPSM semantic CE
//   loss_cst                             AIFCL (λa) against every history frame
//   loss_mo                              MCL (λb), summed over history frames (Eq. 18)
//   loss_depth                           LSS depth BCE
//   loss_seg, loss_pv_seg                MapTRv2 BEV / perspective segmentation BCE
#pragma once

#include <ATen/ATen.h>

#include <functional>
#include <memory>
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
  Range2d range;          ///< data.pc_range
  int64_t num_classes = 3;
  /// Maps this process's positive count to the global mean (DDP all-reduce);
  /// empty = identity. The result is clamped to >= 1 before use.
  std::function<double(double)> reduce_num_pos;
};

/// The weighted loss terms of one step; each a float32 scalar or undefined.
struct LossTerms {
  std::vector<DetectionTerms> layers;      ///< index = decoder layer, last = final
  std::vector<DetectionTerms> o2m_layers;  ///< one-to-many branch, same indexing
  at::Tensor ins_var, ins_dist, vppsm_seg; ///< VPPSM
  at::Tensor o2m_ins_var, o2m_ins_dist;    ///< VPPSM one-to-many instance maps
  at::Tensor cst;                          ///< AIFCL
  at::Tensor mo;                           ///< MCL
  at::Tensor depth;                        ///< LSS depth
  at::Tensor seg, pv_seg;                  ///< MapTRv2 BEV / perspective segmentation
  at::Tensor total;                        ///< sum of every defined term
  double num_pos = 0;                      ///< normaliser used (after reduce, >= 1)
  /// The one-to-one matching of every decoder layer: matches[l][b].
  std::vector<std::vector<Match>> matches;
  /// Log name of the first term that is not finite ("" = every term is);
  /// `total` is then NaN.
  std::string non_finite;

  /// Calls fn(name, value) for every defined term (not `total`), in a fixed order.
  void for_each(const std::function<void(const std::string&, const at::Tensor&)>& fn) const;
};

/// The inputs every loss term reads in one step.
struct StepInputs {
  const models::MapPredictions& pred;
  const std::vector<models::MapPredictions>& history;  ///< [k] = batch.history[k]
  const data::Batch& batch;
  const std::vector<NormalizedTargets>& gts;           ///< current frame, per sample
};

/// One switched-on part of the loss; adds its fields to LossTerms.
class LossTerm {
 public:
  virtual ~LossTerm() = default;
  /// The config section it comes from, e.g. "loss.mcl" (error messages).
  virtual const char* section() const = 0;
  virtual void add(const StepInputs& in, LossTerms& out) = 0;
};

class Criterion {
 public:
  /// Builds one term per switched-on loss section of `opt.loss` (detection
  /// always first: the others read its matching).
  explicit Criterion(CriterionOptions opt);
  ~Criterion();
  Criterion(Criterion&&) noexcept;
  Criterion& operator=(Criterion&&) noexcept;

  /// Throws dtcl::Error(kRuntime, <section>) when a term's input is missing
  /// (e.g. AIFCL on and no history frame given).
  LossTerms operator()(const models::MapPredictions& pred,
                       const std::vector<models::MapPredictions>& history,
                       const data::Batch& batch);

  /// The config sections of the terms, in order ("loss.detection", ...).
  std::vector<std::string> sections() const;
  /// The AIFCL negative bank kept across steps (loss.aifcl.memory_bank).
  AifclMemory& memory() { return *memory_; }
  const CriterionOptions& options() const { return *opt_; }

 private:
  std::unique_ptr<CriterionOptions> opt_;  ///< on the heap: the terms hold references
  std::unique_ptr<AifclMemory> memory_;
  std::vector<std::unique_ptr<LossTerm>> terms_;
};

}  // namespace dtcl::losses
