// The Chamfer-AP evaluator: MapTR's vectorised-map protocol, exactly
// (../shared/spec/eval.md), multi-threaded and deterministic.
//
// Per class and sample, every GT and prediction is resampled to 100 points by
// arc length; a prediction's best GT is the one with the smallest Chamfer
// distance among those whose 2 m flat-cap / mitre buffers intersect (lowest
// GT index on ties); by descending score, a prediction within the threshold
// (inclusive) whose best GT is still free is a TP, anything else an FP (no
// fallback). AP per class is VOC "area" AP over all samples, in float32; the
// mAP is the mean over classes (classes without GT count as 0) of the mean
// over thresholds. Score ties keep input order (sample order, then
// prediction order).
//
// Only pairs that can matter are measured exactly: a pair whose Chamfer
// lower bound exceeds the largest threshold can never be a TP at any
// threshold, so its exact distance is never needed.
//
//   dtcl::eval::EvalOptions opt;                  // nuScenes / MapTR defaults
//   dtcl::eval::EvalResult r = dtcl::eval::evaluate(samples, opt);
//   std::cout << dtcl::eval::format_table(r);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "eval/average_precision.h"

namespace dtcl::eval {

struct EvalOptions {
  /// Class names by label index (MapTR nuScenes order).
  std::vector<std::string> class_names{"divider", "ped_crossing", "boundary"};
  /// Chamfer thresholds in metres, inclusive; each in (0, 100).
  std::vector<double> thresholds{0.5, 1.0, 1.5};
  /// Points every line is resampled to (MapTR: 100, hard-coded there).
  int num_sample_points = 100;
  /// maptrv2 behaviour: a prediction that already has exactly
  /// num_sample_points points is used as given instead of being resampled.
  bool keep_presampled_predictions = false;
  /// Buffer distance of the pair gate in metres (MapTR: 2.0).
  double gate_width = 2.0;
  /// Try the geometric intersection proof before GEOS (same answers).
  bool gate_proof = true;
  /// Worker threads; 0 = all cores. Results do not depend on it.
  int num_threads = 0;

  /// Throws dtcl::Error(kConfig) naming the bad field.
  void validate() const;
};

/// One sample: its GT instances and predictions (model frame, metres).
/// Labels index EvalOptions::class_names; other labels are ignored.
struct EvalSample {
  std::string token;
  std::vector<MapInstance> gts;
  std::vector<ScoredInstance> preds;
};

struct EvalCounters {
  int64_t pairs = 0;           ///< (prediction, GT) pairs of the same class and sample
  int64_t pairs_exact = 0;     ///< pairs whose Chamfer distance was computed
  int64_t gate_calls = 0;      ///< pairs sent to the buffer gate
  int64_t gate_geos = 0;       ///< of those, decided by GEOS
  int64_t dropped_preds = 0;   ///< predictions with < 2 points (not detections)
  int64_t ignored_labels = 0;  ///< instances whose label is not a configured class
};

/// The ApTable's ap[c][t] are float32 values, widened; num_preds counts the
/// predictions with >= 2 points.
struct EvalResult : ApTable {
  /// Mean of ap_mean over all classes.
  double map = 0.0;
  int64_t num_samples = 0;
  int num_threads = 1;
  double seconds = 0.0;
  EvalCounters counters;
};

/// Evaluates `samples`. Throws dtcl::Error(kData, token) for a GT with fewer
/// than 2 points or a non-finite coordinate or score.
EvalResult evaluate(const std::vector<EvalSample>& samples, const EvalOptions& options);

/// The human-readable report: AP per class x threshold, AP per class, mAP,
/// GT / prediction counts, time.
std::string format_table(const EvalResult& r);

/// Threshold presets: "maptr" (nuScenes/AV2 60 x 30 m: 0.5, 1.0, 1.5) and
/// "smn-100x50" (StreamMapNet's 100 x 50 m range: 1.0, 1.5, 2.0). Throws
/// dtcl::Error(kUsage) listing the presets for an unknown name.
std::vector<double> threshold_preset(const std::string& name);

}  // namespace dtcl::eval
