// polyline_raster: fast (bounding-box local) kernel vs dense reference,
// hand-derived occupancies, finite-difference gradients of both.
#include <gtest/gtest.h>

#include <cmath>
#include <ostream>

#include "grad_check.h"
#include "ops/polyline_raster.h"
#include "test_paths.h"

namespace dtcl::ops {
namespace {

using test::grad_check;
using test::max_abs_diff;

constexpr double kFloatTol = 1e-5;

struct RasterCase {
  const char* name;
  int64_t polylines, points;
  PolylineRasterOptions options;
  double lo, hi;    ///< point coordinates ~ U(lo, hi) · canvas size
  bool degenerate;  ///< repeat every point once (zero-length segments)
  bool zero_weights;
};

void PrintTo(const RasterCase& c, std::ostream* os) {
  *os << c.name << "{N=" << c.polylines << " P=" << c.points << " canvas=" << c.options.height
      << "x" << c.options.width << " sigma=" << c.options.sigma << " cutoff=" << c.options.cutoff
      << " range=[" << c.lo << "," << c.hi << "]}";
}

std::pair<at::Tensor, at::Tensor> make_inputs(const RasterCase& c, at::ScalarType dtype) {
  const auto opt = at::TensorOptions().dtype(dtype);
  const at::Tensor scale = at::tensor(
      {static_cast<double>(c.options.width), static_cast<double>(c.options.height)}, opt);
  at::Tensor pts = (at::rand({c.polylines, c.points, 2}, opt) * (c.hi - c.lo) + c.lo) * scale;
  if (c.degenerate) pts = pts.repeat_interleave(2, 1);
  const at::Tensor w =
      c.zero_weights ? at::zeros({c.polylines}, opt) : at::rand({c.polylines}, opt) + 0.5;
  return {pts, w};
}

class PolylineRasterTest : public ::testing::TestWithParam<RasterCase> {};

TEST_P(PolylineRasterTest, FastMatchesReferenceValuesAndGradients) {
  const RasterCase& c = GetParam();
  const auto [pts, w] = make_inputs(c, at::kFloat);
  at::Tensor outs[2], gp[2], gw[2];
  const KernelImpl impls[2] = {KernelImpl::kFast, KernelImpl::kReference};
  for (int i = 0; i < 2; ++i) {
    const at::Tensor p = pts.clone().set_requires_grad(true);
    const at::Tensor ww = w.clone().set_requires_grad(true);
    outs[i] = polyline_raster(p, ww, c.options, impls[i]);
    const at::Tensor r = at::arange(outs[i].numel(), at::kFloat).view(outs[i].sizes()).sin();
    (outs[i] * r).sum().backward();
    gp[i] = p.grad();
    gw[i] = ww.grad();
  }
  ASSERT_EQ(outs[0].sizes(), at::IntArrayRef({c.polylines, c.options.height, c.options.width}));
  EXPECT_LE(max_abs_diff(outs[0], outs[1]), kFloatTol);
  ASSERT_TRUE(gp[0].defined() && gp[1].defined() && gw[0].defined() && gw[1].defined());
  // Gradients sum over up to H·W pixels: compare relative to their scale.
  const double scale_p = 1.0 + max_abs_diff(gp[1], at::zeros_like(gp[1]));
  const double scale_w = 1.0 + max_abs_diff(gw[1], at::zeros_like(gw[1]));
  EXPECT_LE(max_abs_diff(gp[0], gp[1]), kFloatTol * 10 * scale_p);
  EXPECT_LE(max_abs_diff(gw[0], gw[1]), kFloatTol * 10 * scale_w);
}

TEST_P(PolylineRasterTest, FiniteDifferenceGradientsBothImpls) {
  const RasterCase& c = GetParam();
  if (c.polylines == 0) GTEST_SKIP() << "nothing to differentiate";
  // A repeated point is a kink of the distance: moving either copy opens a
  // new segment, so the one-sided derivatives differ and central differences
  // do not apply. Values of that case are checked above and below.
  if (c.degenerate) GTEST_SKIP() << "duplicate points are not differentiable";
  const auto [pts, w] = make_inputs(c, at::kDouble);
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const auto res = grad_check(
        [&](const std::vector<at::Tensor>& x) {
          return polyline_raster(x[0], x[1], c.options, impl);
        },
        {pts, w});
    EXPECT_TRUE(res.ok) << impl << ": " << res.message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, PolylineRasterTest,
    ::testing::Values(
        RasterCase{"inside", 3, 4, {12, 10, 1.0, 3.0}, 0.1, 0.9, false, false},
        RasterCase{"wide_sigma", 2, 3, {10, 8, 2.0, 2.0}, 0.0, 1.0, false, false},
        RasterCase{"partly_outside", 3, 3, {9, 11, 1.0, 3.0}, -0.5, 1.5, false, false},
        RasterCase{"degenerate_segments", 2, 3, {8, 8, 1.0, 3.0}, 0.2, 0.8, true, false},
        RasterCase{"zero_weights", 2, 3, {8, 8, 1.0, 3.0}, 0.2, 0.8, false, true},
        RasterCase{"empty", 0, 5, {8, 8, 1.0, 3.0}, 0.0, 1.0, false, false}),
    [](const ::testing::TestParamInfo<RasterCase>& info) { return std::string(info.param.name); });

// A horizontal segment (2, 5) -> (8, 5), weight 0.5, sigma 1, cutoff 3.
TEST(PolylineRaster, HandDerivedOccupancy) {
  const at::Tensor pts = at::tensor({2.0f, 5.0f, 8.0f, 5.0f}).view({1, 2, 2});
  const at::Tensor w = at::tensor({0.5f});
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor occ = polyline_raster(pts, w, {10, 10, 1.0, 3.0}, impl);
    // Centre (4.5, 4.5): d = 0.5 to the segment's interior.
    EXPECT_NEAR(occ[0][4][4].item<float>(), 0.5 * std::exp(-0.125), 1e-6) << impl;
    // Centre (9.5, 5.5): nearest is the end point, d² = 1.5² + 0.5² = 2.5.
    EXPECT_NEAR(occ[0][5][9].item<float>(), 0.5 * std::exp(-1.25), 1e-6) << impl;
    // Centre (4.5, 8.5): d = 3.5 > R = 3 -> exactly zero.
    EXPECT_EQ(occ[0][8][4].item<float>(), 0.0f) << impl;
    // Rows 4 and 5 are mirror images about y = 5.
    EXPECT_LE(max_abs_diff(occ[0][4], occ[0][5]), 1e-6) << impl;
  }
}

// A polyline of two equal points is a Gaussian blob around that point.
TEST(PolylineRaster, DegenerateSegmentIsAPoint) {
  const at::Tensor pts = at::tensor({3.0f, 4.0f, 3.0f, 4.0f}).view({1, 2, 2});
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor occ = polyline_raster(pts, at::ones({1}), {8, 8, 1.0, 3.0}, impl);
    // Centre (3.5, 5.5): d² = 0.25 + 2.25.
    EXPECT_NEAR(occ[0][5][3].item<float>(), std::exp(-1.25), 1e-6) << impl;
    EXPECT_NEAR(occ[0][3][2].item<float>(), std::exp(-0.25), 1e-6) << impl;
  }
}

// Moving the segment along itself by a small step changes nothing in its
// interior, so the point gradients of a pixel there cancel along x.
TEST(PolylineRaster, InteriorGradientIsPerpendicular) {
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor pts =
        at::tensor({1.0, 5.2, 9.0, 5.2}, at::kDouble).view({1, 2, 2}).set_requires_grad(true);
    const at::Tensor occ =
        polyline_raster(pts, at::ones({1}, at::kDouble), {10, 10, 1.0, 3.0}, impl);
    occ[0][4][4].backward();
    const at::Tensor g = pts.grad()[0];
    EXPECT_NEAR(g[0][0].item<double>() + g[1][0].item<double>(), 0.0, 1e-12) << impl;
    // Pixel centre y = 4.5 lies above the line (y = 5.2): pulling the line up
    // (smaller y) raises occupancy, so d(occ)/dy < 0 for both end points.
    EXPECT_LT(g[0][1].item<double>(), 0.0) << impl;
    EXPECT_LT(g[1][1].item<double>(), 0.0) << impl;
  }
}

TEST(PolylineRaster, RejectsSinglePointPolylines) {
  DTCL_EXPECT_THROW_TYPE_CONTAINS(
      polyline_raster(at::zeros({2, 1, 2}), at::ones({2})), c10::Error,
      "polyline_raster: expected polylines [N, P >= 2, 2], got [2, 1, 2]");
}

}  // namespace
}  // namespace dtcl::ops
