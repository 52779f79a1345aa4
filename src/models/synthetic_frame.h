// A synthetic camera rig and input frame for benchmarks and tests: shapes
// and matrices like a real batch, random images.
//
//   data::FrameBatch f = make_synthetic_frame(1, 6, 480, 800);
#pragma once

#include "data/batch.h"

namespace dtcl::models {

/// N cameras at 1.5 m height, camera n looking along yaw 2πn/N from +y
/// (model frame: x right, y forward, z up), pinhole with f = W/2 on an
/// img_h × img_w image. Fills images (standard normal), intrinsics,
/// cam2model, model2img, img_aug (identity) and can_bus (zeros), float32 CPU.
data::FrameBatch make_synthetic_frame(int64_t B, int64_t N, int64_t img_h, int64_t img_w);

}  // namespace dtcl::models
