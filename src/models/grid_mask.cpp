#include "models/grid_mask.h"

#include <algorithm>

#include "models/model_config.h"

namespace dtcl::models {
namespace {

/// Zeroes stripes [d·i + st, min(d·i + st + l, n)) for i < n / d of a 0/1
/// vector of length n (one axis of the 1.5× canvas).
std::vector<float> stripes(int64_t n, int64_t d, int64_t st, int64_t l) {
  std::vector<float> v(static_cast<size_t>(n), 1.0f);
  for (int64_t i = 0; i < n / d; ++i) {
    const int64_t s = d * i + st;
    for (int64_t j = s; j < std::min(s + l, n); ++j) v[static_cast<size_t>(j)] = 0.0f;
  }
  return v;
}

}  // namespace

GridMaskDraw draw_grid_mask(std::mt19937_64& rng, int64_t h, const GridMaskOptions& opt) {
  TORCH_CHECK(h >= 3, "grid_mask: expected an image height >= 3, got ", h);
  // The draws are written out (not std:: distributions, whose algorithms
  // differ between standard libraries) so a seed gives the same mask
  // everywhere.
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  auto below = [&](int64_t n) { return static_cast<int64_t>(rng() % static_cast<uint64_t>(n)); };
  GridMaskDraw d;
  // MapTR skips the mask when rand() > prob.
  d.apply = uniform() <= opt.prob;
  if (!d.apply) return d;
  d.d = 2 + below(h - 2);  // randint(2, h)
  d.st_h = below(d.d);
  d.st_w = below(d.d);
  return d;
}

at::Tensor grid_mask(int64_t h, int64_t w, const GridMaskDraw& draw, const GridMaskOptions& opt) {
  if (!draw.apply) return at::ones({h, w});
  TORCH_CHECK(
      draw.d >= 2 && draw.st_h >= 0 && draw.st_h < draw.d && draw.st_w >= 0 && draw.st_w < draw.d,
      "grid_mask: expected 2 <= d and 0 <= st_h, st_w < d, got d ", draw.d, ", st_h ", draw.st_h,
      ", st_w ", draw.st_w);
  const int64_t hh = static_cast<int64_t>(1.5 * static_cast<double>(h));
  const int64_t ww = static_cast<int64_t>(1.5 * static_cast<double>(w));
  const int64_t l = std::min(
      std::max(static_cast<int64_t>(static_cast<double>(draw.d) * opt.ratio + 0.5), int64_t{1}),
      draw.d - 1);
  // The canvas is the product of a row and a column profile: a cell is 0
  // when its row or its column lies on a stripe.
  auto rows = opt.use_h ? stripes(hh, draw.d, draw.st_h, l) : std::vector<float>(hh, 1.0f);
  auto cols = opt.use_w ? stripes(ww, draw.d, draw.st_w, l) : std::vector<float>(ww, 1.0f);
  const auto r = at::tensor(rows).slice(0, (hh - h) / 2, (hh - h) / 2 + h);
  const auto c = at::tensor(cols).slice(0, (ww - w) / 2, (ww - w) / 2 + w);
  auto mask = r.unsqueeze(1) * c.unsqueeze(0);
  if (opt.mode == 1) mask = 1 - mask;
  return mask.contiguous();
}

at::Tensor apply_grid_mask(const at::Tensor& images, std::mt19937_64& rng,
                           const GridMaskOptions& opt) {
  TORCH_CHECK(images.dim() >= 2, "grid_mask: expected images [..., H, W], got ", images.sizes());
  const int64_t h = images.size(-2), w = images.size(-1);
  const GridMaskDraw d = draw_grid_mask(rng, h, opt);
  if (!d.apply) return images;
  return images * grid_mask(h, w, d, opt).to(images.options());
}

GridMaskOptions GridMaskOptions::from(const GridMaskConfig& c) {
  GridMaskOptions g;
  g.enabled = c.enabled;
  g.prob = c.prob;
  g.ratio = c.ratio;
  g.mode = c.mode;
  return g;
}

}  // namespace dtcl::models
