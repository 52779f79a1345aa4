// The temporal side of an evaluation input: which scene each sample belongs
// to and the pose of its coordinate frame, so consecutive frames can be
// warped into each other (C-mAP, eval/consistency/cmap.h).
//
// A pose maps the sample's coordinate frame (the frame its vectors are in:
// our model frame, or MapTracker's ego frame for a converted
// submission_vector.json) into the global / city frame.
//
//   std::vector<SequenceFrame> f = ...;                 // one per sample
//   for (const auto& scene : group_by_scene(f)) { ... } // scenes by name
//   Mat4 m = prev2curr(f[i - 1].pose, f[i].pose);
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace dtcl::eval {

/// frame → global: p_global = rotation · p + translation. `rotation` is a
/// row-major 3 × 3 matrix.
struct FramePose {
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> translation{0, 0, 0};
};

/// One sample's place in time.
struct SequenceFrame {
  std::string scene;  ///< scene name / token (nuScenes) or log id (AV2)
  FramePose pose;
};

/// A row-major 4 × 4 homogeneous transform.
using Mat4 = std::array<double, 16>;

/// Sample indices per scene: scenes in ascending byte order of their names
/// (MapTracker iterates `sorted(scene_name2idx)`), and inside a scene the
/// samples in input order (MapTracker keeps its dataset order).
std::vector<std::vector<size_t>> group_by_scene(const std::vector<SequenceFrame>& frames);

/// The transform from `prev`'s frame into `curr`'s frame, built as
/// MapTracker's get_prev2curr_matrix: inverse(curr) as [Rᵀ | −Rᵀt], then
/// inverse(curr) · prev, in float64.
Mat4 prev2curr(const FramePose& prev, const FramePose& curr);

}  // namespace dtcl::eval
