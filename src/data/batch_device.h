// Moving a batch between devices. Every tensor field of FrameBatch,
// MapTargets and Batch is listed once, in for_each_tensor below; to_device
// copies through that list, so a new field is moved as soon as it is listed
// there, and tests/data/batch_device_test.cpp fails (by the struct's size)
// when a field is added to the struct but not to the list.
//
//   data::Batch on_gpu = data::to_device(batch, c10::Device("cuda:0"));
#pragma once

#include <ATen/Tensor.h>
#include <c10/core/Device.h>

#include <vector>

#include "data/batch.h"

namespace dtcl::data {

/// Calls fn(tensor&) for every single tensor and fn(std::vector<at::Tensor>&)
/// for every per-sample tensor list of the targets `t`.
template <class T, class Fn, class ListFn>
void for_each_tensor(T& t, Fn&& fn, ListFn&& list_fn) {
  list_fn(t.labels);
  list_fn(t.points);
  list_fn(t.polyline_vertices);
  list_fn(t.polyline_starts);
  fn(t.semantic_mask);
  list_fn(t.instance_masks);
  fn(t.bev_seg_mask);
  fn(t.pv_seg_mask);
}

/// The same for a frame: its sensor tensors, then its targets.
template <class F, class Fn, class ListFn>
void for_each_frame_tensor(F& f, Fn&& fn, ListFn&& list_fn) {
  fn(f.images);
  fn(f.model2img);
  fn(f.intrinsics);
  fn(f.cam2model);
  fn(f.img_aug);
  fn(f.cam_intrinsics);
  fn(f.cam2ego);
  fn(f.model2ego);
  fn(f.can_bus);
  fn(f.depth);
  for_each_tensor(f.targets, fn, list_fn);
}

/// A copy of `f` with every defined tensor on `device` (tokens kept).
FrameBatch to_device(const FrameBatch& f, const c10::Device& device);
/// A copy of `b` with every defined tensor on `device`, history included.
Batch to_device(const Batch& b, const c10::Device& device);

}  // namespace dtcl::data
