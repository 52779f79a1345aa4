#include "train/grad_clip.h"

#include <cmath>

#include "core/error.h"
#include "core/log.h"

namespace dtcl::train {

double grad_global_norm(const std::vector<torch::Tensor>& params) {
  double sq = 0;
  for (const auto& p : params) {
    const auto& g = p.grad();
    if (!g.defined()) continue;
    const double n = g.detach().to(torch::kFloat64).norm().item<double>();
    sq += n * n;
  }
  return std::sqrt(sq);
}

double clip_grad_global_norm(const std::vector<torch::Tensor>& params, double max_norm) {
  const double norm = grad_global_norm(params);
  if (max_norm <= 0 || !std::isfinite(norm)) return norm;
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0) {
    torch::NoGradGuard ng;
    for (const auto& p : params) {
      if (p.grad().defined()) p.grad().mul_(coef);
    }
  }
  return norm;
}

bool NonFiniteGuard::check(int64_t iter, const std::vector<std::pair<std::string, double>>& terms) {
  for (const auto& [name, value] : terms) {
    if (std::isfinite(value)) continue;
    ++consecutive_;
    if (consecutive_ >= patience_) {
      DTCL_FAIL(ErrorKind::kRuntime, "train", patience_, " non-finite steps in a row (last: ", name,
                "); stopping — lower the lr, enable clipping or check the data");
    }
    log::warn("iteration ", iter, ": non-finite loss term ", name, " (", value, "); step skipped (",
              consecutive_, "/", patience_, " in a row)");
    return false;
  }
  consecutive_ = 0;
  return true;
}

}  // namespace dtcl::train
