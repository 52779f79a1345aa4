// Argoverse 2 options (the `data.av2:` section).
#pragma once

#include "core/config/schema.h"

namespace dtcl::data {

struct Av2Config {
  int train_interval = 1;  ///< use every n-th lidar frame for training
  int val_interval = 4;    ///< use every n-th lidar frame for val / test

  template <class V>
  void visit(V& v) {
    v("train_interval", train_interval, "use every n-th lidar frame for training");
    v("val_interval", val_interval, "use every n-th lidar frame for val / test");
  }
  void validate(const config::Key& k) const {
    config::require(train_interval >= 1, k / "train_interval", "must be >= 1, got ",
                    train_interval);
    config::require(val_interval >= 1, k / "val_interval", "must be >= 1, got ", val_interval);
  }
};

}  // namespace dtcl::data
