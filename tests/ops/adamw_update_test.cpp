// adamw_update: a hand-derived step, the fast kernel bitwise equal to the
// ATen reference (over sizes that exercise the vector body, its remainder and
// the parallel split, with and without weight decay), the fallback for
// non-contiguous tensors and the error texts.
#include "ops/adamw_update.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "bitwise_equal.h"

namespace {

using dtcl::ops::adamw_update;
using dtcl::ops::AdamWStep;
using dtcl::ops::KernelImpl;
using dtcl::test::bitwise_equal;

TEST(AdamWUpdate, HandDerivedFirstStep) {
  // Step 1 from zero moments: m = (1 − β1)·g, v = (1 − β2)·g², and the bias
  // corrections cancel them: p ← p·(1 − lr·wd) − lr·g / (|g| + ε).
  // p = 2, g = 0.5, lr = 0.1, wd = 0.5, ε = 0: 2·0.95 − 0.1 = 1.8.
  for (const auto impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    at::Tensor p = at::full({3}, 2.0f), g = at::full({3}, 0.5f);
    at::Tensor m = at::zeros({3}), v = at::zeros({3});
    AdamWStep s;
    s.lr = 0.1;
    s.weight_decay = 0.5;
    s.eps = 0;
    adamw_update(p, g, m, v, s, impl);
    EXPECT_NEAR(p[0].item<float>(), 1.8f, 1e-6f) << impl;
    EXPECT_NEAR(m[1].item<float>(), 0.05f, 1e-7f) << impl;
    EXPECT_NEAR(v[2].item<float>(), 0.001f * 0.25f, 1e-9f) << impl;
  }
}

TEST(AdamWUpdate, FastEqualsReferenceBitwise) {
  at::manual_seed(3);
  for (const int64_t n : {1, 7, 8, 31, 1000, 70001}) {
    for (const double wd : {0.0, 0.01}) {
      at::Tensor p[2], m[2], v[2];
      p[0] = at::randn({n});
      p[1] = p[0].clone();
      for (int k = 0; k < 2; ++k) {
        m[k] = at::zeros({n});
        v[k] = at::zeros({n});
      }
      for (int64_t step = 1; step <= 4; ++step) {
        const at::Tensor g = at::randn({n}) * 0.05 + 0.002 * static_cast<double>(step);
        AdamWStep s;
        s.lr = 1.2e-3;
        s.weight_decay = wd;
        s.step = step;
        adamw_update(p[0], g, m[0], v[0], s, KernelImpl::kFast);
        adamw_update(p[1], g, m[1], v[1], s, KernelImpl::kReference);
        ASSERT_TRUE(bitwise_equal(p[0], p[1])) << "n " << n << " wd " << wd << " step " << step;
        ASSERT_TRUE(bitwise_equal(m[0], m[1])) << "n " << n << " step " << step;
        ASSERT_TRUE(bitwise_equal(v[0], v[1])) << "n " << n << " step " << step;
      }
    }
  }
}

TEST(AdamWUpdate, NonContiguousTensorsTakeTheReference) {
  at::manual_seed(4);
  at::Tensor p = at::randn({5, 4}).t(), g = at::randn({4, 5});
  at::Tensor m = at::zeros({4, 5}), v = at::zeros({4, 5});
  at::Tensor p2 = p.contiguous(), m2 = m.clone(), v2 = v.clone();
  AdamWStep s;
  s.weight_decay = 0.1;
  adamw_update(p, g, m, v, s);  // kAuto: the transposed parameter is not contiguous
  adamw_update(p2, g, m2, v2, s, KernelImpl::kReference);
  EXPECT_TRUE(bitwise_equal(p, p2));
  EXPECT_THROW(adamw_update(p, g, m, v, s, KernelImpl::kFast), c10::Error);
}

TEST(AdamWUpdate, RejectsMismatchedShapesAndStepZero) {
  at::Tensor p = at::zeros({3}), g = at::zeros({4}), m = at::zeros({3}), v = at::zeros({3});
  try {
    adamw_update(p, g, m, v, AdamWStep{});
    FAIL() << "expected a shape error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected grad and moments of the parameter's shape"),
              std::string::npos)
        << e.what();
  }
  AdamWStep s;
  s.step = 0;
  try {
    adamw_update(p, p.clone(), m, v, s);
    FAIL() << "expected a step error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("step counts from 1"), std::string::npos) << e.what();
  }
}

}  // namespace
