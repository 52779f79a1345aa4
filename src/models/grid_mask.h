// GridMask image augmentation as MapTR / MapTRv2 train with it (their
// `use_grid_mask=True`: GridMask(use_h, use_w, rotate=1, offset=False,
// ratio=0.5, mode=1, prob=0.7)). One draw per forward covers every camera of
// every sample of the batch: with probability `prob` a square grid of period
// d is laid over a canvas 1.5× the image, stripes of width l are marked on
// both axes, the canvas is cropped to the image centre, and the image is
// multiplied by the mask (mode 1 keeps the stripes and zeroes the squares
// between them; mode 0 the other way round). The images are already
// normalised, so a zeroed pixel is the mean colour.
//
//   GridMaskOptions o;  o.prob = 0.7;               // model.grid_mask
//   std::mt19937_64 rng(seed);
//   GridMaskDraw d = draw_grid_mask(rng, /*h=*/480, o);
//   if (d.apply) images = images * grid_mask(480, 800, d, o);   // [H, W] broadcasts
#pragma once

#include <ATen/ATen.h>

#include <cstdint>
#include <random>

namespace dtcl::models {

struct GridMaskConfig;

struct GridMaskOptions {
  /// The GridMask of `model.grid_mask` (rows and columns both striped).
  static GridMaskOptions from(const GridMaskConfig& grid_mask);
  bool enabled = false;
  double prob = 0.7;   ///< chance a forward is masked
  double ratio = 0.5;  ///< stripe width l = clamp(int(d·ratio + 0.5), 1, d − 1)
  int mode = 1;        ///< 1: mask = 1 − stripes (keep the stripes); 0: the stripes are zeroed
  bool use_h = true;   ///< stripes along rows
  bool use_w = true;   ///< stripes along columns
};

/// The random choices of one forward, in the order MapTR draws them: a
/// uniform u (masked when u <= prob), the period d in [2, h), the offsets
/// st_h, st_w in [0, d).
struct GridMaskDraw {
  bool apply = false;
  int64_t d = 2, st_h = 0, st_w = 0;
};

/// Draws one forward's choices for images of height `h` (h >= 3).
GridMaskDraw draw_grid_mask(std::mt19937_64& rng, int64_t h, const GridMaskOptions& opt);

/// The float32 [h, w] mask of `draw` (0 / 1 values); all ones when
/// !draw.apply.
at::Tensor grid_mask(int64_t h, int64_t w, const GridMaskDraw& draw, const GridMaskOptions& opt);

/// Masks images [..., H, W] in training (one draw for the whole tensor);
/// returns them unchanged when the draw does not apply.
at::Tensor apply_grid_mask(const at::Tensor& images, std::mt19937_64& rng,
                           const GridMaskOptions& opt);

}  // namespace dtcl::models
