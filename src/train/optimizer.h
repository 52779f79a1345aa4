// AdamW with parameter groups: backbone parameters get lr × backbone_lr_mult,
// norm weights, biases and (optionally) embeddings get no weight decay.
//
//   auto groups = make_param_groups(model, cfg.train.optimizer, base_lr);
//   auto opt = build_adamw(groups, cfg.train.optimizer);
//   // each step: set_group_lrs(*opt, groups, schedule.factor(iter));
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "train/train_config.h"

namespace dtcl::train {

/// One parameter group before it becomes an optimiser group.
struct ParamGroup {
  std::string name;    ///< "decay", "no_decay", "backbone", "backbone_no_decay"
  double base_lr = 0;  ///< lr at schedule factor 1
  double weight_decay = 0;
  std::vector<std::string> param_names;
  std::vector<torch::Tensor> params;
};

/// True if the parameter `name` (as in named_parameters(), e.g.
/// "decoder.layers.0.norm1.weight") of dimension `dim` is exempt from decay
/// under `cfg`: biases (name ends in "bias"), norm weights (a path component
/// containing "norm" or "bn", or any 1-D weight) and embeddings (a component
/// containing "embed").
bool is_no_decay(const std::string& name, int64_t dim, const OptimizerConfig& cfg);

/// Splits the trainable parameters of `model` into groups (empty groups are
/// dropped; order: decay, no_decay, backbone, backbone_no_decay).
std::vector<ParamGroup> make_param_groups(torch::nn::Module& model, const OptimizerConfig& cfg,
                                          double base_lr);

/// AdamW over `groups` with each group's lr and weight decay (a FusedAdamW:
/// libtorch's AdamW, its update one pass per parameter).
std::unique_ptr<torch::optim::AdamW> build_adamw(const std::vector<ParamGroup>& groups,
                                                 const OptimizerConfig& cfg);

/// Sets group i's lr to groups[i].base_lr × factor.
void set_group_lrs(torch::optim::Optimizer& opt, const std::vector<ParamGroup>& groups,
                   double factor);

}  // namespace dtcl::train
