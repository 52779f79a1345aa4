#include "models/synthetic_frame.h"

#include <cmath>

namespace dtcl::models {

data::FrameBatch make_synthetic_frame(int64_t B, int64_t N, int64_t img_h, int64_t img_w) {
  data::FrameBatch f;
  f.images = torch::randn({B, N, 3, img_h, img_w});
  const double fx = static_cast<double>(img_w) / 2.0;
  auto K = torch::tensor({{fx, 0.0, img_w / 2.0}, {0.0, fx, img_h / 2.0}, {0.0, 0.0, 1.0}},
                         torch::kDouble);
  std::vector<torch::Tensor> c2m, m2i;
  for (int64_t n = 0; n < N; ++n) {
    const double yaw = 2.0 * M_PI * static_cast<double>(n) / static_cast<double>(N);
    // Front camera: cam x → model x, cam z (optical axis) → model y, cam y → −z;
    // then a rotation by yaw about z.
    auto R0 = torch::tensor({{1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, {0.0, -1.0, 0.0}}, torch::kDouble);
    auto Rz = torch::tensor({{std::cos(yaw), -std::sin(yaw), 0.0},
                             {std::sin(yaw), std::cos(yaw), 0.0},
                             {0.0, 0.0, 1.0}},
                            torch::kDouble);
    auto T = torch::eye(4, torch::kDouble);
    T.narrow(0, 0, 3).narrow(1, 0, 3).copy_(torch::matmul(Rz, R0));
    T[2][3] = 1.5;
    auto P = torch::eye(4, torch::kDouble);
    P.narrow(0, 0, 3).narrow(1, 0, 3).copy_(K);
    c2m.push_back(T);
    m2i.push_back(torch::matmul(P, torch::inverse(T)));
  }
  f.cam2model = torch::stack(c2m).to(torch::kFloat).unsqueeze(0).repeat({B, 1, 1, 1});
  f.model2img = torch::stack(m2i).to(torch::kFloat).unsqueeze(0).repeat({B, 1, 1, 1});
  f.intrinsics = K.to(torch::kFloat).view({1, 1, 3, 3}).repeat({B, N, 1, 1});
  f.img_aug = torch::eye(4).view({1, 1, 4, 4}).repeat({B, N, 1, 1});
  // A static rig in the ego frame = model frame (lidar2ego = I).
  f.cam_intrinsics = f.intrinsics.clone();
  f.cam2ego = f.cam2model.clone();
  f.model2ego = torch::eye(4).view({1, 4, 4}).repeat({B, 1, 1});
  f.can_bus = torch::zeros({B, 18});
  return f;
}

}  // namespace dtcl::models
