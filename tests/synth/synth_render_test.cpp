// The synthetic renderer: ray casting by hand, LiDAR geometry, and painted
// markings showing up in the image exactly where their points project.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "synth/camera_rig.h"
#include "synth/ground_paint.h"
#include "synth/renderer.h"
#include "synth/road_network.h"
#include "synth/scene_plan.h"

namespace dtcl::synth {
namespace {

TEST(SynthRender, CastRayHitsGroundAndBoxesByHand) {
  // From 1.5 m above the ground along (1, 0, -0.5): ground at t = 3, x = 3.
  RayHit h = cast_ray({0, 0, 1.5}, {1, 0, -0.5}, {});
  ASSERT_EQ(h.kind, RayHit::kGround);
  EXPECT_NEAR(h.t, 3.0, 1e-12);
  EXPECT_NEAR(h.point.x(), 3.0, 1e-12);
  EXPECT_NEAR(h.point.z(), 0.0, 1e-12);
  // A 2 × 2 × 2 box centred at x = 5 blocks a horizontal ray at its face x = 4.
  Box b;
  b.centre = Vec2(5, 0);
  b.length = 2;
  b.width = 2;
  b.height = 2;
  h = cast_ray({0, 0, 1}, {1, 0, 0}, {b});
  ASSERT_EQ(h.kind, RayHit::kBox);
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_NEAR(h.normal.x(), -1.0, 1e-12);
  // Rotated by 90°, its length runs along y: face at x = 5 - width/2 still 4.
  b.yaw = 1.5707963267948966;
  b.length = 4;
  h = cast_ray({0, 0, 1}, {1, 0, 0}, {b});
  EXPECT_NEAR(h.t, 4.0, 1e-9);
  // Upward rays see the sky; the box hides the ground behind it.
  EXPECT_EQ(cast_ray({0, 0, 1}, {1, 0, 0.1}, {}).kind, RayHit::kSky);
  h = cast_ray({0, 0, 1.5}, {1, 0, -0.25}, {b});  // ground would be at x = 6
  EXPECT_EQ(h.kind, RayHit::kBox);
}

TEST(SynthRender, LidarPointsLieOnTheGroundAndTheBoxes) {
  const World w = build_world(2, 3);
  const GroundPaint paint(w, 0, 0, 10, 10, 0.5);
  Pose3 lidar2global;  // 1.84 m above the ground, axes as nuScenes LIDAR_TOP
  lidar2global.translation = Eigen::Vector3d(500, 500, 1.84);
  lidar2global.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(-1.5707963267948966, Eigen::Vector3d::UnitZ()));
  Box b;
  // With the -90° yaw, lidar +y (forward) is global +x: the box is 10 m ahead.
  b.centre = Vec2(510, 500);
  const std::vector<float> pts = sample_lidar(paint, lidar2global, {b}, 180, 1);
  ASSERT_EQ(pts.size() % 5, 0u);
  ASSERT_GT(pts.size(), 5u * 1000);
  int on_box = 0;
  for (size_t i = 0; i < pts.size(); i += 5) {
    const double x = pts[i], y = pts[i + 1], z = pts[i + 2];
    const double range = std::sqrt(x * x + y * y + z * z);
    EXPECT_GE(range, 0.99);
    EXPECT_LE(range, 70.01);
    EXPECT_GE(pts[i + 4], 0.0f);
    EXPECT_LE(pts[i + 4], 31.0f);
    const bool ground = std::abs(z + 1.84) < 0.02;
    // Box in lidar coordinates: centre (0, 10), length along y.
    const bool box =
        std::abs(x) <= 0.96 && std::abs(y - 10.0) <= 2.26 && z >= -1.86 && z <= -1.84 + 1.61;
    EXPECT_TRUE(ground || box) << x << " " << y << " " << z;
    on_box += box && !ground;
  }
  EXPECT_GT(on_box, 10);
}

// Painted marks project with the pinhole model onto bright pixels, while
// asphalt 0.6 m beside them stays dark.
TEST(SynthRender, MarkingsAppearWherePaintProjects) {
  const uint64_t seed = 21;
  const World w = build_world(seed, 3);
  const Rig rig = make_rig(SizePreset::kTiny);
  const ScenePlan sc = plan_scene(w, seed, 0, 4);
  const Pose3 ego = sc.ego.pose(w, rig.cameras[0].time_offset_s);
  const Vec2 e(ego.translation.x(), ego.translation.y());
  const GroundPaint paint(w, e.x() - 60, e.y() - 60, e.x() + 60, e.y() + 60);
  const std::vector<Box> boxes = boxes_at(w, sc, rig.cameras[0].time_offset_s);
  int tested = 0, brighter = 0;
  for (int c = 0; c < 6; ++c) {
    const RigCamera& cam = rig.cameras[c];
    const Pose3 ego_c = sc.ego.pose(w, cam.time_offset_s);
    const Pose3 cam2global = ego_c * cam.cam2ego;
    const std::vector<Box> bc = boxes_at(w, sc, cam.time_offset_s);
    const cv::Mat img = render_camera(paint, sc, cam, cam2global, bc, 0, c);
    ASSERT_EQ(img.cols, 384);
    ASSERT_EQ(img.rows, 216);
    const Pose3 global2cam = cam2global.inverse();
    auto project = [&](const Vec2& g, cv::Point* px) {
      const Eigen::Vector3d pc = global2cam * Eigen::Vector3d(g.x(), g.y(), 0.0);
      if (pc.z() < 2.0 || pc.z() > 14.0) return false;
      const Eigen::Vector3d uv = cam.K * pc;
      const double u = uv.x() / uv.z(), v = uv.y() / uv.z();
      if (u < 2 || v < 2 || u > cam.width - 3 || v > cam.height - 3) return false;
      *px = cv::Point(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)));
      // Visible: the ray reaches this ground point before any box.
      const Eigen::Vector3d o = cam2global.translation;
      const Eigen::Vector3d d = Eigen::Vector3d(g.x(), g.y(), 0.0) - o;
      const RayHit h = cast_ray(o, d, bc);
      return h.kind == RayHit::kGround && std::abs(h.t - 1.0) < 1e-6;
    };
    auto luma = [&](const cv::Point& p) {
      const cv::Vec3b v = img.at<cv::Vec3b>(p);
      return 0.114 * v[0] + 0.587 * v[1] + 0.299 * v[2];
    };
    for (const Vec2& m : paint_sample_points(w, 1.0)) {
      if ((m - e).norm() > 16.0) continue;
      if (paint.material(m.x(), m.y()) != Material::kWhitePaint &&
          paint.material(m.x(), m.y()) != Material::kYellowPaint)
        continue;
      // An asphalt control point 0.6 m beside the mark (either side).
      Vec2 off;
      bool found = false;
      for (const Vec2& dir : {Vec2(0.6, 0), Vec2(-0.6, 0), Vec2(0, 0.6), Vec2(0, -0.6)}) {
        if (paint.material(m.x() + dir.x(), m.y() + dir.y()) == Material::kAsphalt &&
            paint.material(m.x() + 2 * dir.x(), m.y() + 2 * dir.y()) == Material::kAsphalt) {
          off = m + dir;
          found = true;
          break;
        }
      }
      cv::Point pm, po;
      if (!found || !project(m, &pm) || !project(off, &po)) continue;
      ++tested;
      brighter += luma(pm) > luma(po) + 25.0;
    }
  }
  ASSERT_GT(tested, 20);
  EXPECT_GE(brighter, tested * 9 / 10) << brighter << " of " << tested;
}

TEST(SynthRender, ImagesAreDeterministic) {
  const World w = build_world(4, 3);
  const Rig rig = make_rig(SizePreset::kTiny);
  const ScenePlan sc = plan_scene(w, 4, 1, 3);
  const Pose3 ego = sc.ego.pose(w, 0.0);
  const GroundPaint paint(w, ego.translation.x() - 80, ego.translation.y() - 80,
                          ego.translation.x() + 80, ego.translation.y() + 80);
  const Pose3 cam2global = ego * rig.cameras[3].cam2ego;
  const auto boxes = boxes_at(w, sc, 0.0);
  const cv::Mat a = render_camera(paint, sc, rig.cameras[3], cam2global, boxes, 0, 3);
  const cv::Mat b = render_camera(paint, sc, rig.cameras[3], cam2global, boxes, 0, 3);
  const cv::Mat c = render_camera(paint, sc, rig.cameras[3], cam2global, boxes, 1, 3);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);  // other frame: other exposure and noise
}

}  // namespace
}  // namespace dtcl::synth
