// The synthetic world's geometry: determinism, exact joins, the map file
// read back by the nuScenes map reader, and GT that matches the generator's
// own road geometry.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "data/map/nusc_map.h"
#include "synth/camera_rig.h"
#include "synth/map_writer.h"
#include "synth/road_network.h"
#include "synth/scene_plan.h"
#include "test_paths.h"

namespace dtcl::synth {
namespace {

using namespace dtcl::data;  // the readers the synthetic world is checked with

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + ab * t)).norm();
}

double distance_to_lines(const Vec2& p, const std::vector<std::vector<Vec2>>& lines) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& l : lines) {
    for (size_t i = 0; i + 1 < l.size(); ++i)
      best = std::min(best, point_segment_distance(p, l[i], l[i + 1]));
  }
  return best;
}

// Global → 2-D patch frame of MapTR (data.md §3.1 step 5).
Vec2 to_global(const Point2& local, const Pose3& lidar2global) {
  const Eigen::Vector3d g = lidar2global * Eigen::Vector3d(local.x, local.y, 0.0);
  return Vec2(g.x(), g.y());
}

TEST(SynthWorld, DeterministicForASeed) {
  const World a = build_world(3, 4), b = build_world(3, 4), c = build_world(4, 4);
  EXPECT_EQ(map_expansion_json(a, 3), map_expansion_json(b, 3));
  EXPECT_NE(map_expansion_json(a, 3), map_expansion_json(c, 4));
}

TEST(SynthWorld, MapFileHasEveryLayerAndConsistentRecords) {
  const World w = build_world(6, 3);
  const auto j = nlohmann::json::parse(map_expansion_json(w, 6));
  EXPECT_EQ(j["version"], "1.3");
  for (const char* k : {"node", "line", "polygon", "drivable_area", "road_segment", "road_block",
                        "lane", "ped_crossing", "walkway", "stop_line", "carpark_area",
                        "road_divider", "lane_divider", "traffic_light", "lane_connector"}) {
    ASSERT_TRUE(j.contains(k) && j[k].is_array()) << k;
  }
  EXPECT_TRUE(j["arcline_path_3"].is_object());
  EXPECT_TRUE(j["connectivity"].is_object());
  EXPECT_EQ(j["road_segment"].size(), w.road_segments.size());
  EXPECT_EQ(j["lane"].size(), w.lanes.size());
  EXPECT_EQ(j["ped_crossing"].size(), w.crossings.size());
  size_t road = 0, lane = 0;
  for (const auto& d : w.dividers) (d.road_divider ? road : lane)++;
  EXPECT_EQ(j["road_divider"].size(), road);
  EXPECT_EQ(j["lane_divider"].size(), lane);
  EXPECT_GT(lane, 0u);
  // 3 × 3 intersections; the drivable area lists every road segment's polygon.
  size_t boxes = 0;
  for (const auto& r : j["road_segment"]) boxes += r["is_intersection"].get<bool>();
  EXPECT_EQ(boxes, 9u);
  ASSERT_EQ(j["drivable_area"].size(), 1u);
  EXPECT_EQ(j["drivable_area"][0]["polygon_tokens"].size(), w.road_segments.size());
  // Nodes are shared: no two nodes at the same coordinates.
  std::set<std::pair<double, double>> xy;
  for (const auto& n : j["node"]) xy.insert({n["x"].get<double>(), n["y"].get<double>()});
  EXPECT_EQ(xy.size(), j["node"].size());
  // The reader accepts it and keeps every record of the layers MapTR uses.
  const auto map = map::NuscMap::parse(j.dump(), "synth");
  EXPECT_EQ(map.num_records(map::NuscMap::kPedCrossing), w.crossings.size());
  EXPECT_EQ(map.num_records(map::NuscMap::kRoadSegment), w.road_segments.size());
  EXPECT_EQ(map.num_records(map::NuscMap::kLaneDivider), lane);
}

TEST(SynthWorld, RejectsBadGridSize) {
  DTCL_EXPECT_THROW_WITH(build_world(0, 1),
                         "synth: world size must be 2..12 intersections per side, got 1");
}

TEST(SynthWorld, LinesHaveOneToThreeLanesAndPiecesMeetTheBoxes) {
  const World w = build_world(11, 4);
  ASSERT_EQ(w.lines.size(), 8u);
  bool lanes_seen[4] = {false, false, false, false};
  for (const auto& g : w.lines) {
    ASSERT_GE(g.lanes, 1);
    ASSERT_LE(g.lanes, 3);
    lanes_seen[g.lanes] = true;
    ASSERT_EQ(g.pieces.size(), 5u);
    for (const auto& p : g.pieces) {
      // The bump vanishes with zero slope at both ends.
      EXPECT_NEAR(p.offset(p.u0), 0.0, 1e-12);
      EXPECT_NEAR(p.offset(p.u1), 0.0, 1e-9);
      EXPECT_NEAR(p.slope(p.u0), 0.0, 1e-12);
      EXPECT_NEAR(p.slope(p.u1), 0.0, 1e-9);
    }
  }
  EXPECT_TRUE(lanes_seen[1] || lanes_seen[2] || lanes_seen[3]);
  // Every piece end at an intersection has exactly the box's corners.
  for (const auto& seg : w.road_segments) {
    if (seg.is_intersection) continue;
    const GridLine& g = w.lines[seg.grid_line];
    const double H = g.half_width();
    for (const auto& p : g.pieces) {
      if (!p.box1) continue;
      const Vec2 c = round_mm(g.point(p.u1, H));
      bool found = false;
      for (const auto& box : w.road_segments) {
        if (!box.is_intersection) continue;
        for (const auto& v : box.ring) found = found || (v == c);
      }
      EXPECT_TRUE(found) << c.transpose();
    }
  }
}

TEST(SynthWorld, PointAndTangentFollowTheBump) {
  GridLine g;
  g.vertical = false;
  g.pos = 50.0;
  RoadPiece p;
  p.u0 = 0;
  p.u1 = 100;
  p.amp = 8.0;
  g.pieces = {p};
  // Middle of the bump: offset = amp, slope 0, so a lateral step is along +y.
  const Vec2 m = g.point(50.0, 2.0);
  EXPECT_NEAR(m.x(), 50.0, 1e-9);
  EXPECT_NEAR(m.y(), 50.0 + 8.0 + 2.0, 1e-9);
  // Quarter: offset amp/2, slope amp*pi/L.
  const double s = 8.0 * 3.14159265358979323846 / 100.0;
  const Vec2 q = g.point(25.0, 0.0);
  EXPECT_NEAR(q.y(), 54.0, 1e-9);
  const Vec2 t = g.tangent(25.0);
  EXPECT_NEAR(t.y() / t.x(), s, 1e-12);
  // Vertical lines: +u is +y and the left normal is -x.
  GridLine v;
  v.vertical = true;
  v.pos = 10.0;
  const Vec2 pv = v.point(5.0, 1.0);
  EXPECT_NEAR(pv.x(), 9.0, 1e-12);
  EXPECT_NEAR(pv.y(), 5.0, 1e-12);
}

TEST(SynthRig, NuScenesOrderAxesAndOverlap) {
  const Rig rig = make_rig(SizePreset::kTiny);
  ASSERT_EQ(rig.cameras.size(), 6u);
  const char* order[] = {"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT",
                         "CAM_BACK",  "CAM_BACK_LEFT",   "CAM_BACK_RIGHT"};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(rig.cameras[i].channel, order[i]);
  const RigCamera& front = rig.cameras[0];
  EXPECT_EQ(front.width, 384);
  EXPECT_EQ(front.height, 216);
  EXPECT_NEAR(front.K(0, 0), 1266.4 * 0.24, 1e-9);
  // The optical axis (cam z) looks along ego +x, image right (cam x) along ego -y.
  const Eigen::Matrix3d R = front.cam2ego.rotation.toRotationMatrix();
  EXPECT_NEAR(R.col(2).x(), 1.0, 1e-3);
  EXPECT_NEAR(R.col(0).y(), -1.0, 1e-9);
  EXPECT_NEAR(R.col(1).z(), -1.0, 1e-3);
  // LIDAR_TOP: x right (ego -y), y forward (ego +x).
  const Eigen::Matrix3d L = rig.lidar2ego.rotation.toRotationMatrix();
  EXPECT_NEAR(L.col(0).y(), -1.0, 1e-12);
  EXPECT_NEAR(L.col(1).x(), 1.0, 1e-12);
  // Neighbouring cameras around the ring overlap: gap between optical axes
  // smaller than the sum of their half fields of view.
  const int ring[] = {0, 1, 5, 3, 4, 2};
  for (int k = 0; k < 6; ++k) {
    const RigCamera& a = rig.cameras[ring[k]];
    const RigCamera& b = rig.cameras[ring[(k + 1) % 6]];
    const Eigen::Vector3d za = a.cam2ego.rotation * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d zb = b.cam2ego.rotation * Eigen::Vector3d::UnitZ();
    const double gap = std::acos(std::clamp(za.dot(zb), -1.0, 1.0));
    const double half_a = std::atan(0.5 * a.width / a.K(0, 0)),
                 half_b = std::atan(0.5 * b.width / b.K(0, 0));
    EXPECT_LT(gap, half_a + half_b) << a.channel << " / " << b.channel;
  }
  DTCL_EXPECT_THROW_WITH(parse_size("huge"), "--size: expected tiny | small | full, got 'huge'");
}

TEST(SynthScene, PlausibleSpeedsAndOverlappingFrames) {
  const World w = build_world(5, 4);
  for (int s = 0; s < 6; ++s) {
    const ScenePlan sc = plan_scene(w, 5, s, 10);
    for (int f = 1; f < 10; ++f) {
      const Pose3 a = sc.ego.pose(w, (f - 1) * kKeyFramePeriod),
                  b = sc.ego.pose(w, f * kKeyFramePeriod);
      const double v = (b.translation - a.translation).norm() / kKeyFramePeriod;
      EXPECT_GE(v, 4.9) << sc.name;
      EXPECT_LE(v, 12.1) << sc.name;
      // Heading follows the road: at most a few degrees per half second.
      EXPECT_LT(std::abs(std::remainder(a.yaw() - b.yaw(), 2.0 * 3.14159265358979323846)), 0.2);
    }
    EXPECT_EQ(sc.name, "scene-000" + std::to_string(s + 1));
  }
}

// The map written for a world, read back by the project's map reader: the
// extracted GT of the scenes' frames lies on the generator's own geometry
// (dividers on divider lines, boundaries on curbs, crossing vertices on
// crossing edges or the patch border), and most frames have every class.
TEST(SynthWorld, MapReadBackGtMatchesTheGeneratorGeometry) {
  const uint64_t seed = 9;
  const World w = build_world(seed, 4);
  const auto map = map::NuscMap::parse(map_expansion_json(w, seed), "synth");
  EXPECT_EQ(map.version(), "1.3");
  const Rig rig = make_rig(SizePreset::kTiny);
  std::vector<std::vector<Vec2>> divider_lines, curb_lines, crossing_edges;
  for (const auto& d : w.dividers) divider_lines.push_back(d.line);
  curb_lines = w.curbs;
  for (const auto& c : w.crossings) {
    auto r = c.ring;
    r.push_back(r.front());
    crossing_edges.push_back(r);
  }
  map::MapGtOptions opt;
  int frames = 0, complete = 0;
  int counts[3] = {0, 0, 0};
  for (int s = 0; s < 8; ++s) {
    const ScenePlan sc = plan_scene(w, seed, s, 10);
    for (int f = 0; f < 10; f += 3) {
      const Pose3 lidar2global = sc.ego.pose(w, f * kKeyFramePeriod) * rig.lidar2ego;
      const auto gt = map.extract_gt(lidar2global, opt);
      bool has[3] = {false, false, false};
      for (const auto& inst : gt) {
        ASSERT_GE(inst.label, 0);
        ASSERT_LT(inst.label, 3);
        has[inst.label] = true;
        ++counts[inst.label];
        for (const auto& p : inst.points) {
          const Vec2 g = to_global(p, lidar2global);
          if (inst.label == 0) {
            EXPECT_LT(distance_to_lines(g, divider_lines), 0.01) << sc.name << " frame " << f;
          } else if (inst.label == 2) {
            EXPECT_LT(distance_to_lines(g, curb_lines), 0.01) << sc.name << " frame " << f;
          } else {
            const bool on_border =
                std::abs(std::abs(p.x) - 15.0) < 1e-6 || std::abs(std::abs(p.y) - 30.0) < 1e-6;
            EXPECT_TRUE(on_border || distance_to_lines(g, crossing_edges) < 0.01)
                << sc.name << " frame " << f << " (" << p.x << ", " << p.y << ")";
          }
        }
      }
      ++frames;
      complete += has[0] && has[1] && has[2];
    }
  }
  EXPECT_GT(counts[0], 0);
  EXPECT_GT(counts[1], 0);
  EXPECT_GT(counts[2], 0);
  EXPECT_GE(complete, frames * 7 / 10)
      << complete << " of " << frames << " frames have every class";
}

}  // namespace
}  // namespace dtcl::synth
