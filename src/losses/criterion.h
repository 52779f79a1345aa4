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
// Output: the weighted terms and their sum (losses/loss_terms.h) with the
// matching they used. A term that is not finite stays in the terms (the
// trainer's guard names it and skips that step); nothing is thrown.
//
// Normalisation over an optimiser step (as MapTR normalises over its whole
// batch): the detection terms are divided by the positive count of every
// sample of the step — matched GT instances, Σ_b min(Q, G_b), known from the
// targets alone before any forward — averaged over processes and clamped to
// >= 1 (MapTR's clamp(reduce_mean(num_total_pos), min=1)); per-sample means
// (VPPSM, AIFCL, MCL, depth) are summed over the step's micro-batches and
// divided by its sample count. So batch 4 × accumulate 1, batch 1 ×
// accumulate 4 and 2 processes × batch 2 give one gradient.
//
//   losses::Criterion criterion(train::criterion_options(cfg));
//   losses::NormaliserCounts c = criterion.count(batch);       // per micro-batch
//   auto norm = losses::StepNormalisers::of_step(local_sum, global_sum, world_size);
//   losses::CriterionOutput out = criterion(pred, history_preds, batch, norm);
//   out.losses.total.backward();
//
// Terms and their log names (MapTR's keys where MapTR has the term):
//   loss_cls, loss_pts, loss_dir         final decoder layer (λ1, λ2, λ3 × layer weight)
//   d<l>.loss_cls / _pts / _dir          auxiliary decoder layer l
//   loss_bbox, loss_iou, d<l>.…          MapTR's box terms: weight 0 in every MapTR config, so 0
//   <name>_one2many                      one-to-many branch (× one2many.weight),
//                                        e.g. d0.loss_cls_one2many
//   loss_ins_var, loss_ins_dist          VPPSM discriminative (λc, λd) on Map_inst and
//                                        H_w(Map_inst)
//   loss_ins_var_one2many, …_dist_one2many
//                                        the same on the one-to-many instance maps
//   loss_vppsm_seg                       VPPSM semantic CE
//   loss_cst                             AIFCL (λa) against every history frame
//   loss_mo                              MCL (λb), summed over history frames (Eq. 18)
//   loss_depth                           LSS depth BCE
//   loss_seg, loss_pv_seg                MapTRv2 BEV / perspective segmentation BCE
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "data/batch.h"
#include "losses/loss_term_interface.h"
#include "models/map_predictions.h"

namespace dtcl::losses {

class Criterion {
 public:
  /// Builds one term per switched-on loss section of `opt.loss` (detection
  /// always first: the others read its matching).
  explicit Criterion(CriterionOptions opt);
  ~Criterion();
  Criterion(Criterion&&) noexcept;
  Criterion& operator=(Criterion&&) noexcept;

  /// The normaliser counts of `batch` (its current frame's targets).
  NormaliserCounts count(const data::Batch& batch) const;

  /// Throws dtcl::Error(kRuntime, <section>) when a term's input is missing
  /// (e.g. AIFCL on and no history frame given).
  CriterionOutput operator()(const models::MapPredictions& pred,
                             const std::vector<models::MapPredictions>& history,
                             const data::Batch& batch, const StepNormalisers& norm);
  /// A step of this one forward (its own counts).
  CriterionOutput operator()(const models::MapPredictions& pred,
                             const std::vector<models::MapPredictions>& history,
                             const data::Batch& batch);

  /// Keep what DTCLMapper's terms compared in CriterionOutput::record.
  void set_recording(bool on) { recording_ = on; }

  /// The config sections of the terms, in order ("loss", "loss.one2many", ...).
  std::vector<std::string> sections() const;
  /// The AIFCL negative bank kept across steps (loss.aifcl.memory_bank).
  AifclMemory& memory() { return *memory_; }
  const CriterionOptions& options() const { return *opt_; }

 private:
  std::unique_ptr<CriterionOptions> opt_;  ///< on the heap: the terms hold references
  std::unique_ptr<AifclMemory> memory_;
  std::vector<std::unique_ptr<LossTerm>> terms_;
  bool recording_ = false;
};

}  // namespace dtcl::losses
