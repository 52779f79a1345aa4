#include "train/grad_clip.h"

#include <cmath>

#include "core/error.h"
#include "core/log.h"

namespace dtcl::train {

namespace {

// Σ x² of a float buffer in double: one pass, four independent sums so the
// adds pipeline (and vectorise); the order differs from ATen's reduction
// only in the last bits of a double.
double sum_squares(const float* x, int64_t n) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  int64_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const double a = x[i], b = x[i + 1], c = x[i + 2], d = x[i + 3];
    s0 += a * a;
    s1 += b * b;
    s2 += c * c;
    s3 += d * d;
  }
  for (; i < n; ++i) s0 += static_cast<double>(x[i]) * x[i];
  return (s0 + s1) + (s2 + s3);
}

}  // namespace

double grad_global_norm(const std::vector<torch::Tensor>& params) {
  // The model has hundreds of small gradients: a pass over each one's
  // floats instead of a cast, a norm and a host read per tensor.
  double sq = 0;
  for (const auto& p : params) {
    const auto& g = p.grad();
    if (!g.defined()) continue;
    if (g.device().is_cpu() && g.scalar_type() == torch::kFloat && g.is_contiguous()) {
      sq += sum_squares(g.data_ptr<float>(), g.numel());
    } else {
      sq += g.detach().to(torch::kFloat64).pow(2).sum().item<double>();
    }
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

bool NonFiniteGuard::check(int64_t iter,
                           const std::vector<std::pair<std::string, double>>& terms) {
  for (const auto& [name, value] : terms) {
    if (std::isfinite(value)) continue;
    ++consecutive_;
    if (consecutive_ >= patience_) {
      DTCL_FAIL(ErrorKind::kRuntime, "train", patience_, " non-finite steps in a row (last: ",
                name, "); stopping — lower the lr, enable clipping or check the data");
    }
    log::warn("iteration ", iter, ": non-finite loss term ", name, " (", value,
              "); step skipped (", consecutive_, "/", patience_, " in a row)");
    return false;
  }
  consecutive_ = 0;
  return true;
}

}  // namespace dtcl::train
