// A deterministic, nuScenes-val-like evaluation input for benchmarks and
// tests: per sample ~20 GT instances (open dividers, closed ped-crossing
// rings, long boundaries with raw vertex counts) inside the 30 x 60 m patch,
// and exactly 50 predictions of 20 points (noisy copies of GTs with high
// scores, duplicates, wrong classes, and low-score clutter), scores rounded
// to float32 like sigmoid outputs.
//
//   auto samples = dtcl::eval::make_synthetic_eval_input({.num_samples = 6019});
#pragma once

#include <cstdint>
#include <vector>

#include "eval/chamfer_ap.h"

namespace dtcl::eval {

struct SyntheticEvalSpec {
  int num_samples = 6019;     ///< nuScenes val
  int gts_per_sample = 20;    ///< on average (uniform 15..25)
  int preds_per_sample = 50;  ///< the decoder's top-k
  int pred_points = 20;       ///< MapTR's fixed_ptsnum_per_pred_line
  uint64_t seed = 0;
};

/// The same spec always gives the same samples, on every platform.
std::vector<EvalSample> make_synthetic_eval_input(const SyntheticEvalSpec& spec);

}  // namespace dtcl::eval
