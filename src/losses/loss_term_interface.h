// What one loss term of the Criterion (losses/criterion.h) reads and
// writes: the criterion's options, the step's normalisers, the inputs of
// one forward (StepInputs) and its output (CriterionOutput), and the
// LossTerm interface every switched-on `loss:` section implements
// (losses/criterion_terms.h makes them). Apart from the Criterion so that the
// terms do not include the class that owns them.
//
//   class MyTerm : public LossTerm {
//     const char* section() const override { return "loss.my"; }
//     void add(const StepInputs& in, CriterionOutput& out) override { ... }
//   };
#pragma once

#include <ATen/ATen.h>

#include <vector>

#include "data/batch.h"
#include "losses/aifcl_loss.h"
#include "losses/detection_loss.h"
#include "losses/loss_config.h"
#include "losses/loss_terms.h"
#include "losses/map_matcher.h"
#include "losses/mcl_loss.h"
#include "models/map_predictions.h"

namespace dtcl::losses {

struct CriterionOptions {
  LossConfig loss;
  Range2d range;  ///< data.pc_range
  int64_t num_classes = 3;
  int64_t num_queries = 50;     ///< one-to-one instance queries Q (model.num_queries)
  int64_t num_queries_o2m = 0;  ///< one-to-many instance queries (model.hybrid.num_queries)
};

/// What a micro-batch contributes to its step's normalisers, from its
/// targets alone; the trainer sums them over the step (and the processes).
struct NormaliserCounts {
  double num_pos = 0;      ///< Σ_b min(Q, G_b): MapTR's num_total_pos
  double num_pos_o2m = 0;  ///< Σ_b min(Q_o2m, repeats · G_b)
  double samples = 0;      ///< B

  std::vector<double> to_vector() const { return {num_pos, num_pos_o2m, samples}; }
  /// Throws dtcl::Error(kRuntime) unless `v` has the three counts.
  static NormaliserCounts from_vector(const std::vector<double>& v);
};

/// What the terms of one step are divided by.
struct StepNormalisers {
  /// max(num_pos of the step over every process / world size, 1).
  double num_pos = 1;
  double num_pos_o2m = 1;
  /// Samples of this process's step (per-sample means are weighted B / samples).
  double samples = 1;

  /// `local`: summed over this process's micro-batches; `global`: over
  /// every process too.
  static StepNormalisers of_step(const NormaliserCounts& local, const NormaliserCounts& global,
                                 int world_size);
  /// A step of this one micro-batch on one process.
  static StepNormalisers of_batch(const NormaliserCounts& c) { return of_step(c, c, 1); }
};

/// What DTCLMapper's own terms compared, kept when the criterion records
/// (a step record lets an outside implementation of the paper's equations
/// recompute them).
struct CriterionRecord {
  AifclInputs aifcl_current;  ///< AIFCL's current instances per sample
  AifclInputs aifcl_history;  ///< the history instances, centres in the current frame
  AifclTrace aifcl_trace;     ///< anchors, positives, negatives
  at::Tensor mcl_current;     ///< float [B, C, H, W] occupancy of the current frame
  std::vector<at::Tensor>
      mcl_history;  ///< [k]: history frame k warped into the current, [B, C, H, W]
  std::vector<at::Tensor> mcl_valid;  ///< [k]: its valid cells
};

/// The criterion's result: the terms and the matching they used.
struct CriterionOutput {
  LossTerms losses;
  /// One-to-one matching of every decoder layer: matches[l][b].
  std::vector<std::vector<Match>> matches;
  /// One-to-many matching (against the repeated GT), o2m_matches[l][b].
  std::vector<std::vector<Match>> o2m_matches;
  /// The current frame's targets as the terms read them, per sample.
  std::vector<NormalizedTargets> gts;
  StepNormalisers norm;    ///< what the terms were divided by
  CriterionRecord record;  ///< filled when Criterion::set_recording(true)
};

/// The inputs every loss term reads in one forward.
struct StepInputs {
  const models::MapPredictions& pred;
  const std::vector<models::MapPredictions>& history;  ///< [k] = batch.history[k]
  const data::Batch& batch;
  const std::vector<NormalizedTargets>& gts;  ///< current frame, per sample
  const StepNormalisers& norm;
  /// B / norm.samples: the weight of this micro-batch's per-sample means.
  double sample_weight = 1.0;
  bool record = false;  ///< fill CriterionOutput::record
};

/// One switched-on part of the loss; adds its terms to the output.
class LossTerm {
 public:
  virtual ~LossTerm() = default;
  /// The config section it comes from, e.g. "loss.mcl" (error messages).
  virtual const char* section() const = 0;
  virtual void add(const StepInputs& in, CriterionOutput& out) = 0;
};

}  // namespace dtcl::losses
