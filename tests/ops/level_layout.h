// The multi-level value layout shared by the attention-kernel tests: levels
// (H_l, W_l) concatenated row-major into S = Σ H_l·W_l rows.
#pragma once

#include <ATen/ATen.h>

#include <utility>
#include <vector>

namespace dtcl::test {

struct LevelLayout {
  at::Tensor shapes;   ///< int64 [L, 2] (H_l, W_l)
  at::Tensor starts;   ///< int64 [L], first row of each level
  int64_t total = 0;   ///< S
  int64_t levels = 0;  ///< L
};

inline LevelLayout make_level_layout(const std::vector<std::pair<int64_t, int64_t>>& levels) {
  std::vector<int64_t> flat, starts;
  int64_t s = 0;
  for (const auto& [h, w] : levels) {
    flat.push_back(h);
    flat.push_back(w);
    starts.push_back(s);
    s += h * w;
  }
  LevelLayout out;
  out.levels = static_cast<int64_t>(levels.size());
  out.shapes = at::tensor(flat, at::kLong).view({out.levels, 2});
  out.starts = at::tensor(starts, at::kLong);
  out.total = s;
  return out;
}

}  // namespace dtcl::test
