#include "losses/mcl_loss.h"

#include "ops/polyline_raster.h"
#include "ops/soft_union.h"

namespace dtcl::losses {
namespace {

// Cell centres of the grid, float [H·W, 2] (x, y) in metres, row-major.
at::Tensor cell_centres(const OccupancyGrid& g, const at::TensorOptions& opt) {
  const auto xs = at::arange(g.width, opt) * g.resolution + (g.xmin + 0.5 * g.resolution);
  const auto ys = at::arange(g.height, opt) * g.resolution + (g.ymin + 0.5 * g.resolution);
  const auto mesh = at::meshgrid({ys, xs}, "ij");
  return at::stack({mesh[1].flatten(), mesh[0].flatten()}, 1);
}

}  // namespace

at::Tensor soft_polyline_raster(const at::Tensor& polylines, const OccupancyGrid& grid,
                                double sigma) {
  TORCH_CHECK(polylines.dim() == 3 && polylines.size(2) == 2 && polylines.size(1) >= 2,
              "soft_polyline_raster: expected polylines [N, P >= 2, 2], got ", polylines.sizes());
  TORCH_CHECK(sigma > 0, "soft_polyline_raster: expected sigma > 0, got ", sigma);
  if (polylines.size(0) == 0) return at::zeros({grid.height, grid.width}, polylines.options());
  // The ops kernel works in pixel units: x = column, y = row, pixel (0, 0)
  // spans [0, 1)², so a cell centre (j + ½, i + ½) is the metric centre.
  const auto lo = at::tensor({grid.xmin, grid.ymin}, polylines.options());
  const auto px = (polylines - lo) / grid.resolution;
  ops::PolylineRasterOptions ro;
  ro.height = grid.height;
  ro.width = grid.width;
  ro.sigma = sigma / grid.resolution;
  const auto w = at::ones({polylines.size(0)}, polylines.options().requires_grad(false));
  const auto occ = ops::polyline_raster(px, w, ro);  // [N, H, W]
  return ops::soft_union(occ);                       // 1 − Π_i (1 − o_i)
}

at::Tensor class_occupancy(const at::Tensor& cls_logits, const at::Tensor& points,
                           const Range2d& range, const OccupancyGrid& grid,
                           const OccupancyOptions& opt) {
  TORCH_CHECK(cls_logits.dim() == 3 && points.dim() == 4 && cls_logits.size(0) == points.size(0) &&
                  cls_logits.size(1) == points.size(1),
              "class_occupancy: expected cls_logits [B, Q, C] and points [B, Q, P, 2], got ",
              cls_logits.sizes(), " and ", points.sizes());
  const int64_t b_size = cls_logits.size(0), c_size = cls_logits.size(2);
  const auto selected = (cls_logits.detach().sigmoid() >= opt.threshold).cpu();  // [B, Q, C]
  std::vector<at::Tensor> per_sample;
  for (int64_t b = 0; b < b_size; ++b) {
    const auto metres = denormalize_points(points[b], range);  // [Q, P, 2]
    std::vector<at::Tensor> per_class;
    for (int64_t c = 0; c < c_size; ++c) {
      const auto idx = selected[b].select(1, c).nonzero().squeeze(1).to(points.device());
      per_class.push_back(soft_polyline_raster(metres.index_select(0, idx), grid, opt.sigma));
    }
    per_sample.push_back(at::stack(per_class));
  }
  return at::stack(per_sample);
}

WarpedGrid warp_to_current(const at::Tensor& history, const at::Tensor& history2current_se2,
                           const OccupancyGrid& grid) {
  TORCH_CHECK(history.dim() == 4 && history.size(2) == grid.height && history.size(3) == grid.width,
              "warp_to_current: expected history [B, C, ", grid.height, ", ", grid.width, "], got ",
              history.sizes());
  TORCH_CHECK(history2current_se2.dim() == 3 && history2current_se2.size(0) == history.size(0) &&
                  history2current_se2.size(1) == 3 && history2current_se2.size(2) == 3,
              "warp_to_current: expected history2current_se2 [B, 3, 3], got ",
              history2current_se2.sizes());
  const auto opt = history.options().requires_grad(false);
  const auto c2h = at::inverse(history2current_se2.to(at::kDouble)).to(history.scalar_type());
  const auto p = cell_centres(grid, opt);  // [HW, 2] in the current frame
  // p_hist = R·p + t for each sample: [B, HW, 2].
  const auto r = c2h.slice(1, 0, 2).slice(2, 0, 2).to(history.device());
  const auto t = c2h.slice(1, 0, 2).select(2, 2).to(history.device());
  const auto ph = at::matmul(p.unsqueeze(0), r.transpose(1, 2)) + t.unsqueeze(1);
  // grid_sample's normalised coordinates (align_corners = false: −1 and 1
  // are the outer edges of the canvas).
  const auto gx = (ph.select(2, 0) - grid.xmin) / (grid.width * grid.resolution) * 2 - 1;
  const auto gy = (ph.select(2, 1) - grid.ymin) / (grid.height * grid.resolution) * 2 - 1;
  const auto g = at::stack({gx, gy}, -1).reshape({history.size(0), grid.height, grid.width, 2});
  WarpedGrid out;
  out.grid = at::grid_sampler(history, g, /*bilinear*/ 0, /*zeros*/ 0, /*align_corners=*/false);
  out.valid = ((gx.abs() <= 1) & (gy.abs() <= 1))
                  .to(history.scalar_type())
                  .reshape({history.size(0), 1, grid.height, grid.width});
  return out;
}

at::Tensor occupancy_discrepancy(const at::Tensor& a, const at::Tensor& b, const at::Tensor& valid,
                                 MclVariant variant) {
  TORCH_CHECK(a.dim() == 4 && a.sizes() == b.sizes() && valid.dim() == 4 &&
                  valid.size(0) == a.size(0) && valid.size(1) == 1,
              "occupancy_discrepancy: expected a, b [B, C, H, W] and valid [B, 1, H, W], got ",
              a.sizes(), ", ", b.sizes(), " and ", valid.sizes());
  const auto v = valid.to(a.scalar_type());
  switch (variant) {
    case MclVariant::kL1: {
      const auto n = v.sum({1, 2, 3}).clamp_min(1) * static_cast<double>(a.size(1));
      return (((a - b).abs() * v).sum({1, 2, 3}) / n).mean();
    }
    case MclVariant::kDice: {
      const auto inter = (a * b * v).sum({2, 3});
      const auto sum = ((a + b) * v).sum({2, 3});
      return (1 - (2 * inter + 1) / (sum + 1)).mean();
    }
    case MclVariant::kIou: {
      const auto inter = (a * b * v).sum({2, 3});
      const auto uni = ((a + b - a * b) * v).sum({2, 3});
      return (1 - (inter + 1) / (uni + 1)).mean();
    }
  }
  TORCH_CHECK(false, "occupancy_discrepancy: unknown variant");
  return at::Tensor();
}

}  // namespace dtcl::losses
