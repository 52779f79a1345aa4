// Puts a module in eval mode for a scope and restores its training mode
// after, also when the scope is left by an exception.
//
//   { models::EvalModeScope eval_mode(*model); model->forward(...); }
#pragma once

#include <torch/nn/module.h>

namespace dtcl::models {

class EvalModeScope {
 public:
  explicit EvalModeScope(torch::nn::Module& m) : m_(m), was_training_(m.is_training()) {
    if (was_training_) m_.eval();
  }
  ~EvalModeScope() {
    if (was_training_) m_.train();
  }
  EvalModeScope(const EvalModeScope&) = delete;
  EvalModeScope& operator=(const EvalModeScope&) = delete;

 private:
  torch::nn::Module& m_;
  bool was_training_;
};

}  // namespace dtcl::models
