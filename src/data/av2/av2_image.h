// Argoverse 2 image geometry (data.md §4.5): MapTR pads every ring camera
// (bottom / right) to the largest size, 2048 × 2048, then scales by 0.3 and
// pads to a multiple of 32 — so the portrait ring_front_center and the
// landscape cameras share one 640 × 640 canvas. Padding bottom / right does
// not move pixels, so this equals the nuScenes pipeline (resize the image,
// place it top-left) on a canvas of the padded square's size.
//
//   ImageGeometry g = av2_image_geometry(1550, 2048, opt, 2048);  // 640 × 640
//   pipeline::load_image(path, opt, rng, chw, g);
#pragma once

#include "data/pipeline/image_pipeline.h"

namespace dtcl::data::av2 {

/// pipeline::image_geometry of a width × height image whose canvas is the
/// `pad_size` square scaled by opt.scale and padded to opt.pad_divisor.
/// img_aug stays diag(scale, scale, 1, 1).
pipeline::ImageGeometry av2_image_geometry(int width, int height, const pipeline::ImageOptions& opt,
                                           int pad_size);

}  // namespace dtcl::data::av2
