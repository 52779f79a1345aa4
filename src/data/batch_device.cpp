#include "data/batch_device.h"

namespace dtcl::data {
namespace {

void move(at::Tensor& t, const c10::Device& d) {
  if (t.defined()) t = t.to(d);
}

}  // namespace

FrameBatch to_device(const FrameBatch& f, const c10::Device& device) {
  FrameBatch o = f;
  for_each_frame_tensor(
      o, [&](at::Tensor& t) { move(t, device); },
      [&](std::vector<at::Tensor>& v) {
        for (auto& t : v) move(t, device);
      });
  return o;
}

Batch to_device(const Batch& b, const c10::Device& device) {
  Batch o;
  o.current = to_device(b.current, device);
  for (const auto& h : b.history) o.history.push_back(to_device(h, device));
  o.history2current = b.history2current;
  o.history2current_se2 = b.history2current_se2;
  move(o.history2current, device);
  move(o.history2current_se2, device);
  return o;
}

}  // namespace dtcl::data
