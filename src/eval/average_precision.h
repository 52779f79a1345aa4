// The AP side shared by the Chamfer AP (eval/chamfer_ap.h) and MapTracker's
// consistency-aware AP (eval/consistency/cmap.h): VOC "area" AP of ranked
// detections, the per-class × per-threshold table both report, and its rows
// in the human-readable report.
//
//   std::vector<Ranked> all = ...;            // one class, descending score
//   float ap = ranked_average_precision<float>(all.size(), num_gts,
//                                              [&](size_t k) { return all[k].tp; });
//   os << format_ap_rows(result, "AP@", "AP", {{"GT", &result.num_gts}});
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

namespace dtcl::eval {

/// VOC "area" AP (mmdet `average_precision`, mode 'area') in float32:
/// recall 0 / precision 0 in front, recall 1 / precision 0 at the end,
/// precision made non-increasing from the right, and the sum of
/// (r[i+1] - r[i]) * p[i+1] where recall changes (numpy float32 sum).
float average_precision_area(const std::vector<float>& recalls,
                             const std::vector<float>& precisions);
/// The same in float64 (MapTracker's C-mAP keeps its TP / FP sums in
/// float64; eval/consistency/cmap.h).
double average_precision_area_f64(const std::vector<double>& recalls,
                                  const std::vector<double>& precisions);

/// The area AP of `n` detections of one class in descending score, of which
/// `is_tp(k)` says whether the k-th is a true positive, against `num_gts`
/// ground truths: cumulative TP / FP counts in T (float: numpy's float32
/// cumsum of the Chamfer AP; double: MapTracker's float64), recall
/// tp / max(num_gts, eps), precision tp / max(tp + fp, eps), eps the float32
/// machine epsilon (np.finfo(np.float32).eps) in both.
template <class T, class IsTp>
T ranked_average_precision(size_t n, int64_t num_gts, IsTp&& is_tp) {
  static_assert(std::is_same_v<T, float> || std::is_same_v<T, double>, "float or double");
  const T eps = static_cast<T>(std::numeric_limits<float>::epsilon());
  const T den = std::max(static_cast<T>(num_gts), eps);
  std::vector<T> recalls(n), precisions(n);
  T tp = 0, fp = 0;
  for (size_t k = 0; k < n; ++k) {
    (is_tp(k) ? tp : fp) += T(1);
    recalls[k] = tp / den;
    precisions[k] = tp / std::max(tp + fp, eps);
  }
  if constexpr (std::is_same_v<T, float>) {
    return average_precision_area(recalls, precisions);
  } else {
    return average_precision_area_f64(recalls, precisions);
  }
}

/// AP per class and threshold with the counts behind it.
struct ApTable {
  std::vector<std::string> class_names;
  std::vector<double> thresholds;
  /// ap[c][t]: AP of class c at thresholds[t].
  std::vector<std::vector<double>> ap;
  /// Mean over thresholds per class.
  std::vector<double> ap_mean;
  std::vector<int64_t> num_gts;    ///< per class, over all samples
  std::vector<int64_t> num_preds;  ///< per class, the predictions ranked

  /// Names the classes and thresholds; every AP and count 0.
  void reset(const std::vector<std::string>& names, const std::vector<double>& ts);
};

/// One count column of format_ap_rows: its header and a value per class.
struct ApCountColumn {
  const char* header;
  const std::vector<int64_t>* per_class;
};

/// The per-class rows of an AP report: a header line `class`, one
/// `<threshold_prefix><threshold_key>` column per threshold, `mean_header`
/// and the count headers; then per class its APs, their mean (%.4f) and its
/// counts, columns 9 wide, the class column as wide as the longest name
/// (at least 12).
std::string format_ap_rows(const ApTable& t, const std::string& threshold_prefix,
                           const char* mean_header, const std::vector<ApCountColumn>& counts);

/// A threshold as a metrics key, like Python's str(float): "0.5", "1.0".
std::string threshold_key(double t);

}  // namespace dtcl::eval
