// Synthetic camera rigs and frames for the model tests.
#pragma once

#include "models/synthetic_frame.h"

namespace dtcl::models::test_util {

inline data::FrameBatch make_frame(int64_t B, int64_t N, int64_t img_h, int64_t img_w) {
  return make_synthetic_frame(B, N, img_h, img_w);
}

}  // namespace dtcl::models::test_util
