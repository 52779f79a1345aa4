// LossSum: a loss term before its normalisation — the unnormalised sum and
// the count it is divided by — so that a caller can sum both over every
// sample of an optimiser step (micro-batches and ranks) before dividing.
//
//   LossSum s = losses::seg_bce_loss(logits, mask, 4.0);
//   at::Tensor term = s.normalized() * weight;   // sum / max(1, count)
#pragma once

#include <ATen/ATen.h>

#include <algorithm>

namespace dtcl::losses {

struct LossSum {
  at::Tensor sum;      ///< float scalar, differentiable
  double count = 0.0;  ///< what the reference divides the sum by
  /// sum / max(1, count): the reference's `.sum() / max(1.0, n)` (for an
  /// element mean, count >= 1 whenever the input is not empty).
  at::Tensor normalized() const { return sum / std::max(1.0, count); }
};

}  // namespace dtcl::losses
