#include "train/optimizer.h"

#include "core/error.h"
#include "train/fused_adamw.h"

namespace dtcl::train {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// The path components of a dotted parameter name, last one (the tensor
/// name: "weight", "bias") excluded.
std::vector<std::string> module_components(const std::string& name) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t i = 0; i <= name.size(); ++i) {
    if (i == name.size() || name[i] == '.') {
      parts.push_back(name.substr(start, i - start));
      start = i + 1;
    }
  }
  if (!parts.empty()) parts.pop_back();
  return parts;
}

}  // namespace

bool is_no_decay(const std::string& name, int64_t dim, const OptimizerConfig& cfg) {
  if (cfg.no_decay_bias && ends_with(name, "bias")) return true;
  const auto comps = module_components(name);
  if (cfg.no_decay_norm) {
    // LayerNorm / BatchNorm / GroupNorm weights are 1-D; a module named
    // "*norm*" or "bn*" marks them even when the layout differs.
    if (dim == 1) return true;
    for (const auto& c : comps) {
      if (c.find("norm") != std::string::npos || c.rfind("bn", 0) == 0) return true;
    }
  }
  if (cfg.no_decay_embedding) {
    for (const auto& c : comps) {
      if (c.find("embed") != std::string::npos) return true;
    }
    const auto last_dot = name.rfind('.');
    const std::string leaf = last_dot == std::string::npos ? name : name.substr(last_dot + 1);
    if (leaf.find("embed") != std::string::npos) return true;
  }
  return false;
}

std::vector<ParamGroup> make_param_groups(torch::nn::Module& model, const OptimizerConfig& cfg,
                                          double base_lr) {
  std::vector<ParamGroup> g(4);
  g[0].name = "decay";
  g[1].name = "no_decay";
  g[2].name = "backbone";
  g[3].name = "backbone_no_decay";
  for (int i = 0; i < 4; ++i) {
    const bool backbone = i >= 2;
    const bool no_decay = i % 2 == 1;
    g[i].base_lr = base_lr * (backbone ? cfg.backbone_lr_mult : 1.0);
    g[i].weight_decay = no_decay ? 0.0 : cfg.weight_decay;
  }
  for (const auto& item : model.named_parameters(/*recurse=*/true)) {
    const torch::Tensor& p = item.value();
    if (!p.requires_grad()) continue;
    bool backbone = false;
    for (const auto& key : cfg.backbone_keys) {
      if (!key.empty() && item.key().find(key) != std::string::npos) backbone = true;
    }
    const bool nd = is_no_decay(item.key(), p.dim(), cfg);
    ParamGroup& dst = g[(backbone ? 2 : 0) + (nd ? 1 : 0)];
    dst.param_names.push_back(item.key());
    dst.params.push_back(p);
  }
  std::vector<ParamGroup> out;
  for (auto& x : g) {
    if (!x.params.empty()) out.push_back(std::move(x));
  }
  DTCL_CHECK(!out.empty(), ErrorKind::kConfig, "model", "has no trainable parameters");
  return out;
}

std::unique_ptr<torch::optim::AdamW> build_adamw(const std::vector<ParamGroup>& groups,
                                                 const OptimizerConfig& cfg) {
  std::vector<torch::optim::OptimizerParamGroup> og;
  for (const auto& g : groups) {
    auto opts = std::make_unique<torch::optim::AdamWOptions>(g.base_lr);
    opts->betas({cfg.betas[0], cfg.betas[1]}).eps(cfg.eps).weight_decay(g.weight_decay);
    og.emplace_back(g.params, std::move(opts));
  }
  torch::optim::AdamWOptions defaults(groups.front().base_lr);
  defaults.betas({cfg.betas[0], cfg.betas[1]}).eps(cfg.eps).weight_decay(cfg.weight_decay);
  return std::make_unique<FusedAdamW>(std::move(og), defaults);
}

void set_group_lrs(torch::optim::Optimizer& opt, const std::vector<ParamGroup>& groups,
                   double factor) {
  auto& pg = opt.param_groups();
  TORCH_CHECK(pg.size() == groups.size(), "set_group_lrs: expected ", groups.size(),
              " optimiser groups, got ", pg.size());
  for (size_t i = 0; i < pg.size(); ++i) {
    static_cast<torch::optim::AdamWOptions&>(pg[i].options()).lr(groups[i].base_lr * factor);
  }
}

}  // namespace dtcl::train
