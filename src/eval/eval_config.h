// Evaluation configuration (the `eval:` section of a config file).
#pragma once

#include <vector>

#include "core/config/schema.h"

namespace dtcl::eval {

struct EvalConfig {
  std::vector<double> thresholds{0.5, 1.0, 1.5};  ///< Chamfer thresholds, metres
  int num_sample_points = 100;                    ///< resampling for Chamfer
  int num_threads = 0;                            ///< 0 = all cores

  template <class V>
  void visit(V& v) {
    v("thresholds", thresholds, "Chamfer distance thresholds in metres");
    v("num_sample_points", num_sample_points, "points per polyline for Chamfer");
    v("num_threads", num_threads, "evaluator threads, 0 = all cores");
  }
  void validate(const config::Key& k) const {
    config::require(!thresholds.empty(), k / "thresholds", "needs at least one threshold");
    for (double t : thresholds) {
      config::require(t > 0, k / "thresholds", "thresholds must be > 0, got ", t);
    }
    config::require_min(k / "num_sample_points", num_sample_points, 2);
    config::require_min(k / "num_threads", num_threads, 0);
  }
};

}  // namespace dtcl::eval
