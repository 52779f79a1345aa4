// The LSS camera geometries (model.view_transformer.lss.geometry) on a
// hand-derived rig: the nuScenes test world's front camera and LIDAR_TOP,
// with the camera's ego pose 0.5 m ahead of the key frame's (ego motion
// between the camera and lidar timestamps).
//
//   K (original 160 × 90) = [[80, 0, 80], [0, 80, 45], [0, 0, 1]]; img_aug =
//   scale 0.5 (input 80 × 45, padded to 80 × 48); cam2ego: (1.5, 0, 1.5),
//   quaternion (0.5, −0.5, 0.5, −0.5) (cam z → ego x, cam x → −ego y, cam y
//   → −ego z); lidar2ego: (1, 0, 1.8), yaw −90° (lidar x → −ego y, lidar y →
//   ego x).
//   Frustum cell (row 2, col 4) of a 3 × 5 grid = input pixel (79, 47) =
//   original pixel (158, 94); at depth 10: camera (9.75, 6.125, 10) → ego
//   (11.5, −9.75, −4.625) → lidar (9.75, 10.5, −6.425) with the static
//   extrinsics (MapTRv2), and lidar (9.75, 11.0, −6.425) through the
//   camera's own ego pose 0.5 m further along ego x (model_frame).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/geometry/pose.h"
#include "model_test_util.h"
#include "models/dtcl_mapper.h"
#include "models/lss.h"

namespace dtcl::models {
namespace {

torch::Tensor t4(const Eigen::Matrix4d& m) {
  torch::Tensor t = torch::empty({4, 4}, torch::kFloat);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) t[r][c] = static_cast<float>(m(r, c));
  return t;
}

torch::Tensor t3(const Eigen::Matrix3d& m) {
  torch::Tensor t = torch::empty({3, 3}, torch::kFloat);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) t[r][c] = static_cast<float>(m(r, c));
  return t;
}

struct Rig {
  Eigen::Matrix3d K;
  Pose3 cam2ego, lidar2ego, cam2model_moving, cam2model_static;
  Eigen::Matrix4d aug = Eigen::Matrix4d::Identity();
  Rig() {
    K << 80, 0, 80, 0, 80, 45, 0, 0, 1;
    cam2ego = Pose3::from_wxyz({0.5, -0.5, 0.5, -0.5}, {1.5, 0.0, 1.5});
    const double h = std::sqrt(0.5);
    lidar2ego = Pose3::from_wxyz({h, 0.0, 0.0, -h}, {1.0, 0.0, 1.8});
    Pose3 motion;  // the camera's ego pose in the key frame's ego frame
    motion.translation = Eigen::Vector3d(0.5, 0.0, 0.0);
    cam2model_moving = lidar2ego.inverse() * motion * cam2ego;
    cam2model_static = lidar2ego.inverse() * cam2ego;
    aug(0, 0) = aug(1, 1) = 0.5;
  }
  // [1, 1, ...] batch tensors.
  torch::Tensor k_raw() const { return t3(K).view({1, 1, 3, 3}); }
  torch::Tensor k_aug() const { return t3(aug.topLeftCorner<3, 3>() * K).view({1, 1, 3, 3}); }
  torch::Tensor img_aug() const { return t4(aug).view({1, 1, 4, 4}); }
  torch::Tensor c2e() const { return t4(cam2ego.matrix()).view({1, 1, 4, 4}); }
  torch::Tensor l2e() const { return t4(lidar2ego.matrix()).view({1, 4, 4}); }
  torch::Tensor c2m(const Pose3& p) const { return t4(p.matrix()).view({1, 1, 4, 4}); }
};

TEST(LssGeometry, MapTRv2GoesCameraEgoLidarWithStaticExtrinsics) {
  const Rig r;
  const auto d = torch::tensor({10.0f});
  const auto v2 =
      lss_frustum_points_maptrv2(r.k_raw(), r.img_aug(), r.c2e(), r.l2e(), d, 3, 5, 48, 80);
  ASSERT_EQ(v2.sizes(), torch::IntArrayRef({1, 1, 1, 3, 5, 3}));
  EXPECT_TRUE(torch::allclose(v2[0][0][0][2][4], torch::tensor({9.75f, 10.5f, -6.425f}), 0, 1e-4))
      << v2[0][0][0][2][4];
  // The model-frame geometry through the moving camera's own ego pose:
  // 0.5 m further along lidar y (= ego x).
  const auto moving = lss_frustum_points(r.k_aug(), r.c2m(r.cam2model_moving), d, 3, 5, 48, 80);
  EXPECT_TRUE(
      torch::allclose(moving[0][0][0][2][4], torch::tensor({9.75f, 11.0f, -6.425f}), 0, 1e-4))
      << moving[0][0][0][2][4];
  EXPECT_GT((moving - v2).abs().max().item<float>(), 0.45f);
  // Everywhere on the grid, MapTRv2's points are cam → ego → lidar with the
  // static extrinsics (undoing img_aug then K⁻¹ = K_aug⁻¹).
  const auto stat = lss_frustum_points(r.k_aug(), r.c2m(r.cam2model_static), d, 3, 5, 48, 80);
  EXPECT_TRUE(torch::allclose(v2, stat, 0, 1e-4)) << (v2 - stat).abs().max();
  // Cell (0, 0): input pixel (0, 0) = original (0, 0) → camera (−10, −5.625,
  // 10) → ego (11.5, 10, 7.125) → lidar (−10, 10.5, 5.325).
  EXPECT_TRUE(torch::allclose(v2[0][0][0][0][0], torch::tensor({-10.0f, 10.5f, 5.325f}), 0, 1e-4))
      << v2[0][0][0][0][0];
}

TEST(LssGeometry, CameraVectorOfEachGeometry) {
  const Rig r;
  // MapTRv2: original K, img_aug, cam2ego's 3 × 4.
  const auto v = lss_camera_vector(r.k_raw(), r.img_aug(), r.c2e());
  ASSERT_EQ(v.sizes(), torch::IntArrayRef({1, 22}));
  const auto head = torch::tensor({80.0f, 80.0f, 80.0f, 45.0f, 0.5f, 0.0f, 0.0f, 0.5f, 0.0f, 0.0f});
  EXPECT_TRUE(torch::equal(v[0].narrow(0, 0, 10), head)) << v;
  EXPECT_TRUE(torch::equal(v[0].narrow(0, 10, 12), r.c2e()[0][0].narrow(0, 0, 3).reshape({12})));
  // Translation of cam2ego (row-major 3 × 4: entries 3, 7, 11) = (1.5, 0, 1.5).
  EXPECT_FLOAT_EQ(v[0][13].item<float>(), 1.5f);
  EXPECT_FLOAT_EQ(v[0][21].item<float>(), 1.5f);
}

// Which inputs each geometry reads: the other fields may hold anything.
TEST(LssGeometry, ForwardReadsOnlyItsGeometrysInputs) {
  const Rig r;
  LssCameraInputs cams{r.k_aug(), r.c2m(r.cam2model_moving), r.img_aug(), r.k_raw(), r.c2e(),
                       r.l2e()};
  LssCameraInputs junk_model = cams;
  junk_model.intrinsics = torch::eye(3).view({1, 1, 3, 3}) * 7;
  junk_model.cam2model = torch::eye(4).view({1, 1, 4, 4});
  LssCameraInputs junk_v2 = cams;
  junk_v2.cam_intrinsics = torch::eye(3).view({1, 1, 3, 3}) * 7;
  junk_v2.cam2ego = torch::eye(4).view({1, 1, 4, 4});
  junk_v2.model2ego = torch::eye(4).view({1, 4, 4});
  auto opts = LssOptions(16, 8, 4, {-15, -30, 15, 30}).dbound({1.0, 20.0, 2.0}).aspp_mid(8);
  // The same seed gives both the same weights.
  torch::manual_seed(3);
  Lss v2(LssOptions(opts).geometry(LssGeometry::kMapTRv2));
  torch::manual_seed(3);
  Lss mf(opts);
  const auto feats = torch::randn({1, 1, 16, 3, 5});
  torch::NoGradGuard ng;
  v2->eval();
  mf->eval();
  const auto a = v2->forward(feats, cams, 48, 80).bev;
  EXPECT_TRUE(torch::equal(a, v2->forward(feats, junk_model, 48, 80).bev));
  EXPECT_FALSE(torch::equal(a, v2->forward(feats, junk_v2, 48, 80).bev));
  const auto b = mf->forward(feats, cams, 48, 80).bev;
  EXPECT_TRUE(torch::equal(b, mf->forward(feats, junk_v2, 48, 80).bev));
  // The model-frame geometry needs only its three inputs, bit for bit.
  LssCameraInputs model_only;
  model_only.intrinsics = cams.intrinsics;
  model_only.cam2model = cams.cam2model;
  model_only.img_aug = cams.img_aug;
  EXPECT_TRUE(torch::equal(b, mf->forward(feats, model_only, 48, 80).bev));
  // The two geometries differ on this moving rig.
  EXPECT_FALSE(torch::equal(a, b));
  // maptrv2 without its inputs is refused by name.
  LssCameraInputs missing = cams;
  missing.model2ego = torch::Tensor();
  try {
    v2->forward(feats, missing, 48, 80);
    ADD_FAILURE() << "expected a c10::Error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("lss.geometry maptrv2 expects cam_intrinsics, cam2ego "
                                         "and model2ego, got no model2ego"),
              std::string::npos)
        << e.what();
  }
}

// The whole model hands the batch's cam_intrinsics / cam2ego / model2ego to
// the maptrv2 geometry: on the synthetic rig (static, model frame = ego,
// no resize) both geometries see the same cameras up to rounding; moving
// cam2model (ego motion) changes only the model-frame one.
TEST(LssGeometry, ModelPassesTheBatchFields) {
  auto m = test_util::tiny_model_config();
  m.view_transformer.kind = ViewTransformerKind::kLss;
  data::ModelDataSpec spec;
  spec.pc_range = {-15.0, -30.0, 15.0, 30.0};
  spec.num_classes = 3;
  spec.bev_h = 16;
  spec.bev_w = 8;
  spec.num_cams = 2;
  auto options = [&](const ModelConfig& c) { return DTCLMapperOptions(c, spec); };
  torch::manual_seed(0);
  DTCLMapper mf(options(m));
  m.view_transformer.lss.geometry = LssGeometry::kMapTRv2;
  m.validate(config::Key("model"));
  torch::manual_seed(0);
  DTCLMapper v2(options(m));
  mf->eval();
  v2->eval();
  torch::NoGradGuard ng;
  auto frame = test_util::make_frame(1, 2, 64, 96);
  const ForwardOptions fo;
  const auto a = v2->forward(frame, fo).bev;
  const auto b = mf->forward(frame, fo).bev;
  EXPECT_TRUE(torch::allclose(a, b, 1e-4, 1e-4)) << (a - b).abs().max();
  auto moved = frame;
  moved.cam2model = frame.cam2model.clone();
  moved.cam2model.select(3, 3).narrow(2, 1, 1).add_(3.0);  // 3 m along model y
  EXPECT_TRUE(torch::equal(v2->forward(moved, fo).bev, a));
  EXPECT_FALSE(torch::allclose(mf->forward(moved, fo).bev, b, 1e-4, 1e-4));
}

}  // namespace
}  // namespace dtcl::models
