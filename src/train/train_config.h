// Training configuration (the `train:` section of a config file).
#pragma once

#include <string>

#include "core/config/schema.h"

namespace dtcl::train {

struct OptimizerConfig {
  double lr = 3e-4;
  double weight_decay = 0.01;
  double backbone_lr_mult = 0.1;

  template <class V>
  void visit(V& v) {
    v("lr", lr, "base learning rate (for the effective batch below)");
    v("weight_decay", weight_decay, "AdamW weight decay");
    v("backbone_lr_mult", backbone_lr_mult, "lr multiplier of the image backbone");
  }
  void validate(const config::Key& k) const {
    config::require(lr > 0, k / "lr", "must be > 0, got ", lr);
    config::require(weight_decay >= 0, k / "weight_decay", "must be >= 0, got ", weight_decay);
    config::require(backbone_lr_mult >= 0, k / "backbone_lr_mult", "must be >= 0, got ",
                    backbone_lr_mult);
  }
};

struct TrainConfig {
  int epochs = 24;
  int num_threads = 0;  ///< intra-op threads, 0 = all cores
  std::string device = "cpu";
  OptimizerConfig optimizer;

  template <class V>
  void visit(V& v) {
    v("epochs", epochs, "training epochs");
    v("num_threads", num_threads, "intra-op threads, 0 = all cores");
    v("device", device, "cpu | cuda | cuda:N");
    v("optimizer", optimizer, "AdamW settings");
  }
  void validate(const config::Key& k) const {
    config::require(epochs >= 1, k / "epochs", "must be >= 1, got ", epochs);
    config::require(num_threads >= 0, k / "num_threads", "must be >= 0, got ", num_threads);
  }
};

}  // namespace dtcl::train
