// Argoverse 2 options (the `data.av2:` section).
#pragma once

#include <string>

#include "core/config/schema.h"

namespace dtcl::data {

struct Av2Config {
  int train_interval = 1;  ///< use every n-th lidar frame for training
  int val_interval = 4;    ///< use every n-th lidar frame for val / test
  /// Largest |lidar - image| time (ms) for a ring-camera image to belong to a
  /// sweep (data.md §4.4); sweeps lacking a camera are dropped.
  double sync_tolerance_ms = 16.67;
  /// Images are padded (bottom / right) to this square before the resize,
  /// so every camera gets the same canvas (data.md §4.5).
  int image_pad_size = 2048;
  /// Skip the 6 logs MapTR excludes (map changes, converter failures).
  bool exclude_failed_logs = true;
  /// Vector-GT rule set (data.md §4.6): "maptrv2" (default) or "maptr"
  /// (MapTR main branch).
  std::string gt_rules = "maptrv2";

  template <class V>
  void visit(V& v) {
    v("train_interval", train_interval, "use every n-th lidar frame for training");
    v("val_interval", val_interval, "use every n-th lidar frame for val / test");
    v("sync_tolerance_ms", sync_tolerance_ms, "camera-to-lidar matching tolerance (ms)");
    v("image_pad_size", image_pad_size, "pad images to this square before resizing");
    v("exclude_failed_logs", exclude_failed_logs, "skip the 6 logs MapTR excludes");
    v("gt_rules", gt_rules, "vector GT rules: maptrv2 (default) or maptr");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "train_interval", train_interval, 1);
    config::require_min(k / "val_interval", val_interval, 1);
    config::require(sync_tolerance_ms > 0.0, k / "sync_tolerance_ms", "must be > 0, got ",
                    sync_tolerance_ms);
    config::require_min(k / "image_pad_size", image_pad_size, 1);
    config::require(gt_rules == "maptrv2" || gt_rules == "maptr", k / "gt_rules",
                    "expected 'maptrv2' or 'maptr', got '", gt_rules, "'");
  }
};

}  // namespace dtcl::data
