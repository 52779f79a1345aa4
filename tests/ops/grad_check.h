// A small finite-difference gradient checker for the ops tests (libtorch
// 1.13's C++ API has no gradcheck). Double precision, central differences.
#pragma once

#include <ATen/ATen.h>
#include <torch/csrc/autograd/autograd.h>

#include <functional>
#include <string>
#include <vector>

namespace dtcl::test {

/// Central-difference step. With double inputs the truncation error is
/// O(eps²) ~ 1e-12 and the rounding error ~ 1e-16 / eps ~ 1e-10.
constexpr double kFiniteDiffEps = 1e-6;
/// Allowed |analytic - numeric| per element: atol + rtol·|numeric|.
constexpr double kGradAtol = 1e-6;
constexpr double kGradRtol = 1e-4;

struct GradCheckResult {
  bool ok = true;
  std::string message;  ///< first mismatch, "" when ok
};

/// Checks d(sum(f(x) * r))/dx_i for every element of every input in
/// `inputs` (double tensors) against central differences, for a fixed random
/// projection r. `f` must be deterministic. Inputs listed in `inputs` are the
/// ones differentiated; f may capture other tensors.
inline GradCheckResult grad_check(
    const std::function<at::Tensor(const std::vector<at::Tensor>&)>& f,
    std::vector<at::Tensor> inputs) {
  for (auto& x : inputs) x = x.detach().clone().set_requires_grad(true);
  const at::Tensor out = f(inputs);
  const at::Tensor r = at::randn(out.sizes(), out.options().requires_grad(false));
  const at::Tensor s = (out * r).sum();
  const auto grads = torch::autograd::grad({s}, inputs, {}, /*retain_graph=*/false,
                                           /*create_graph=*/false, /*allow_unused=*/true);
  GradCheckResult res;
  at::NoGradGuard no_grad;
  for (size_t i = 0; i < inputs.size(); ++i) {
    // Perturb through the raw pointer: x shares its storage with args[i].
    at::Tensor x = inputs[i].detach().clone().contiguous();
    double* px = x.data_ptr<double>();
    const at::Tensor analytic = grads[i].defined() ? grads[i].reshape({-1}).contiguous()
                                                   : at::zeros({x.numel()}, x.options());
    const double* pa = analytic.data_ptr<double>();
    std::vector<at::Tensor> args(inputs.begin(), inputs.end());
    for (auto& a : args) a = a.detach();
    args[i] = x;
    for (int64_t k = 0; k < x.numel(); ++k) {
      const double orig = px[k];
      px[k] = orig + kFiniteDiffEps;
      const double up = (f(args) * r).sum().item<double>();
      px[k] = orig - kFiniteDiffEps;
      const double down = (f(args) * r).sum().item<double>();
      px[k] = orig;
      const double numeric = (up - down) / (2 * kFiniteDiffEps);
      const double a = pa[k];
      if (std::abs(a - numeric) > kGradAtol + kGradRtol * std::abs(numeric)) {
        res.ok = false;
        res.message = "input " + std::to_string(i) + " element " + std::to_string(k) +
                      ": analytic " + std::to_string(a) + ", numeric " + std::to_string(numeric);
        return res;
      }
    }
  }
  return res;
}

/// max |a - b| (0 for empty tensors).
inline double max_abs_diff(const at::Tensor& a, const at::Tensor& b) {
  if (a.numel() == 0) return 0.0;
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}

}  // namespace dtcl::test
