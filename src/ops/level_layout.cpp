// Reading the multi-level layout (spatial_shapes, level_start_index) shared
// by the deformable-attention and GKT ops.
#include "ops/detail/kernels.h"

namespace dtcl::ops::detail {

LevelLayout read_level_layout(const at::Tensor& spatial_shapes, const at::Tensor& level_start_index,
                              int64_t num_value_rows, const char* op) {
  TORCH_CHECK(spatial_shapes.dim() == 2 && spatial_shapes.size(1) == 2, op,
              ": expected spatial_shapes [L, 2], got ", spatial_shapes.sizes());
  TORCH_CHECK(spatial_shapes.scalar_type() == at::kLong, op,
              ": expected int64 spatial_shapes, got ", spatial_shapes.scalar_type());
  TORCH_CHECK(level_start_index.dim() == 1 && level_start_index.size(0) == spatial_shapes.size(0),
              op, ": expected level_start_index [", spatial_shapes.size(0), "], got ",
              level_start_index.sizes());
  TORCH_CHECK(level_start_index.scalar_type() == at::kLong, op,
              ": expected int64 level_start_index, got ", level_start_index.scalar_type());
  const at::Tensor shapes = spatial_shapes.to(at::kCPU).contiguous();
  const at::Tensor starts = level_start_index.to(at::kCPU).contiguous();
  const int64_t* sp = shapes.data_ptr<int64_t>();
  const int64_t* st = starts.data_ptr<int64_t>();
  LevelLayout out;
  int64_t total = 0;
  for (int64_t l = 0; l < shapes.size(0); ++l) {
    TORCH_CHECK(sp[2 * l] > 0 && sp[2 * l + 1] > 0, op, ": expected positive level sizes, got (",
                sp[2 * l], ", ", sp[2 * l + 1], ") at level ", l);
    TORCH_CHECK(st[l] == total, op, ": expected level_start_index[", l, "] = ", total, ", got ",
                st[l]);
    out.height.push_back(sp[2 * l]);
    out.width.push_back(sp[2 * l + 1]);
    out.start.push_back(st[l]);
    total += sp[2 * l] * sp[2 * l + 1];
  }
  TORCH_CHECK(total == num_value_rows, op, ": expected value with S = sum H_l*W_l = ", total,
              " rows, got ", num_value_rows);
  return out;
}

}  // namespace dtcl::ops::detail
