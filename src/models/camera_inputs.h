// What the network reads of one time step: the camera images, the camera
// geometry and the CAN bus — never targets, depth or tokens, which only the
// criterion reads (data/batch.h documents every field's dtype, shape and
// frame).
//
//   models::MapPredictions p = model->forward(models::CameraInputs::of(batch.current), {});
#pragma once

#include <ATen/Tensor.h>

#include "data/batch.h"

namespace dtcl::models {

struct CameraInputs {
  at::Tensor images;          ///< float32 [B, N, 3, H, W], normalised, padded
  at::Tensor model2img;       ///< float32 [B, N, 4, 4] (gkt / bevformer)
  at::Tensor intrinsics;      ///< float32 [B, N, 3, 3] at the input resolution (lss)
  at::Tensor cam2model;       ///< float32 [B, N, 4, 4] (lss)
  at::Tensor img_aug;         ///< float32 [B, N, 4, 4] (lss)
  at::Tensor cam_intrinsics;  ///< float32 [B, N, 3, 3] original resolution (lss, MapTRv2 geometry)
  at::Tensor cam2ego;         ///< float32 [B, N, 4, 4] (lss, MapTRv2 geometry)
  at::Tensor model2ego;       ///< float32 [B, 4, 4] (lss, MapTRv2 geometry)
  at::Tensor can_bus;         ///< float32 [B, 18] (gkt / bevformer with use_can_bus)

  /// The sensor fields of a loaded frame (tensors shared, not copied).
  static CameraInputs of(const data::FrameBatch& f) {
    return CameraInputs{f.images,         f.model2img, f.intrinsics, f.cam2model, f.img_aug,
                        f.cam_intrinsics, f.cam2ego,   f.model2ego,  f.can_bus};
  }
};

}  // namespace dtcl::models
