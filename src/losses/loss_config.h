// Loss configuration (the `loss:` section of a config file).
#pragma once

#include "core/config/schema.h"

namespace dtcl::losses {

struct LossConfig {
  double cls_weight = 2.0;   ///< λ1, focal classification
  double pts_weight = 5.0;   ///< λ2, point L1
  double dir_weight = 0.005; ///< λ3, direction

  template <class V>
  void visit(V& v) {
    v("cls_weight", cls_weight, "focal classification weight");
    v("pts_weight", pts_weight, "point L1 weight");
    v("dir_weight", dir_weight, "direction loss weight");
  }
  void validate(const config::Key& k) const {
    config::require(cls_weight >= 0, k / "cls_weight", "must be >= 0, got ", cls_weight);
    config::require(pts_weight >= 0, k / "pts_weight", "must be >= 0, got ", pts_weight);
    config::require(dir_weight >= 0, k / "dir_weight", "must be >= 0, got ", dir_weight);
  }
};

}  // namespace dtcl::losses
