// Moving a batch to a device: every field arrives, and the field list that
// to_device copies through covers the whole struct (a field added to
// FrameBatch or MapTargets without being listed fails here by size).
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "data/batch_device.h"

namespace dtcl::data {
namespace {

TEST(BatchDevice, TheFieldListCoversEveryMember) {
  FrameBatch f;
  size_t tensors = 0, lists = 0;
  for_each_frame_tensor(
      f, [&](at::Tensor&) { ++tensors; }, [&](std::vector<at::Tensor>&) { ++lists; });
  // Only the tokens are not tensors.
  EXPECT_EQ(sizeof(FrameBatch), tensors * sizeof(at::Tensor) +
                                    lists * sizeof(std::vector<at::Tensor>) +
                                    sizeof(std::vector<std::string>));
  EXPECT_EQ(sizeof(Batch),
            sizeof(FrameBatch) + sizeof(std::vector<FrameBatch>) + 2 * sizeof(at::Tensor));
}

TEST(BatchDevice, ToDeviceKeepsEveryField) {
  Batch b;
  b.current.images = at::rand({1, 2, 3, 4, 4});
  b.current.model2img = at::rand({1, 2, 4, 4});
  b.current.targets.labels = {at::tensor({0, 2}, at::kLong)};
  b.current.targets.points = {at::rand({2, 2, 3, 2})};
  b.current.targets.polyline_vertices = {at::rand({5, 2}, at::kDouble)};
  b.current.targets.polyline_starts = {at::tensor({0, 2, 5}, at::kLong)};
  b.current.tokens = {"t0"};
  b.history.push_back(b.current);
  b.history2current_se2 = at::eye(3).reshape({1, 1, 3, 3});
  const Batch o = to_device(b, at::kCPU);
  EXPECT_TRUE(o.current.images.equal(b.current.images));
  EXPECT_TRUE(o.current.targets.labels[0].equal(b.current.targets.labels[0]));
  EXPECT_TRUE(o.current.targets.polyline_vertices[0].equal(b.current.targets.polyline_vertices[0]));
  EXPECT_TRUE(o.current.targets.polyline_starts[0].equal(b.current.targets.polyline_starts[0]));
  EXPECT_EQ(o.current.tokens, b.current.tokens);
  ASSERT_EQ(o.history.size(), 1u);
  EXPECT_TRUE(o.history[0].model2img.equal(b.current.model2img));
  EXPECT_FALSE(o.current.depth.defined());
  EXPECT_FALSE(o.history2current.defined());
  EXPECT_TRUE(o.history2current_se2.equal(b.history2current_se2));
}

}  // namespace
}  // namespace dtcl::data
