#include "eval/frame_sequence.h"

#include <algorithm>
#include <map>

namespace dtcl::eval {
namespace {

Mat4 to_mat4(const std::array<double, 9>& r, const std::array<double, 3>& t) {
  return {r[0], r[1], r[2], t[0], r[3], r[4], r[5], t[1],
          r[6], r[7], r[8], t[2], 0.0,  0.0,  0.0,  1.0};
}

}  // namespace

std::vector<std::vector<size_t>> group_by_scene(const std::vector<SequenceFrame>& frames) {
  std::map<std::string, std::vector<size_t>> by_name;  // std::map: byte order, like sorted()
  for (size_t i = 0; i < frames.size(); ++i) by_name[frames[i].scene].push_back(i);
  std::vector<std::vector<size_t>> out;
  out.reserve(by_name.size());
  for (auto& kv : by_name) out.push_back(std::move(kv.second));
  return out;
}

Mat4 prev2curr(const FramePose& prev, const FramePose& curr) {
  const std::array<double, 9>& r = curr.rotation;
  const std::array<double, 9> rt{r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8]};
  std::array<double, 3> t{};
  for (int i = 0; i < 3; ++i) {
    double s = 0.0;
    for (int k = 0; k < 3; ++k)
      s += rt[static_cast<size_t>(3 * i + k)] * curr.translation[static_cast<size_t>(k)];
    t[static_cast<size_t>(i)] = -s;
  }
  const Mat4 g2c = to_mat4(rt, t);
  const Mat4 p2g = to_mat4(prev.rotation, prev.translation);
  Mat4 out{};
  for (size_t i = 0; i < 4; ++i) {
    for (size_t j = 0; j < 4; ++j) {
      double s = 0.0;
      for (size_t k = 0; k < 4; ++k) s += g2c[4 * i + k] * p2g[4 * k + j];
      out[4 * i + j] = s;
    }
  }
  return out;
}

}  // namespace dtcl::eval
