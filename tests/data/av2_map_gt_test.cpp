// Argoverse 2 map JSON and vector GT on the two real av2-api maps. The
// dummy map's GT is derived by hand (identity rotation: ego = city − t).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "av2_fixture_paths.h"
#include "core/error.h"
#include "data/av2/av2_gt.h"
#include "data/av2/av2_log.h"
#include "data/av2/av2_map.h"

namespace dtcl::data::av2 {
namespace {

std::string dummy_map() { return test::av2_dummy_map(); }
std::string log_dir() { return test::av2_val_log_dir(); }

TEST(Av2Map, DummyMapWithDanglingIds) {
  DTCL_REQUIRE_FIXTURE(dummy_map());
  Av2Map m = read_av2_map(dummy_map());
  ASSERT_EQ(m.lanes.size(), 3u);
  EXPECT_EQ(m.crossings.size(), 2u);
  ASSERT_EQ(m.areas.size(), 1u);
  const LaneSegment* l = m.lane(93269421);
  ASSERT_NE(l, nullptr);
  EXPECT_FALSE(l->is_intersection);
  EXPECT_EQ(l->left_mark_type, "SOLID_YELLOW");
  EXPECT_FALSE(l->left_neighbor.has_value());
  EXPECT_EQ(l->right_neighbor, 93269520);
  EXPECT_EQ(l->successors, (std::vector<int64_t>{93269500}));
  ASSERT_EQ(l->left_boundary.size(), 3u);
  EXPECT_DOUBLE_EQ(l->left_boundary[2].x(), 890.29);
  EXPECT_DOUBLE_EQ(l->left_boundary[2].z(), -19.66);
  // Successor 93269554 and neighbour 93269458 are not in the local map.
  EXPECT_EQ(m.lane(93269554), nullptr);
  EXPECT_EQ(m.lane(93269458), nullptr);
  // The drivable-area ring is closed on reading.
  const Polyline3& ring = m.areas.begin()->second.boundary;
  EXPECT_EQ(ring.front(), ring.back());
  // Lane polygon and centreline (av2 definitions).
  Polyline3 poly = l->polygon();
  ASSERT_EQ(poly.size(), 2u + 3u + 1u);
  EXPECT_EQ(poly.front(), poly.back());
  Polyline3 c = l->centerline(10);
  ASSERT_EQ(c.size(), 10u);
  EXPECT_NEAR(c[0].x(), 0.5 * (873.97 + 874.01), 1e-9);
  EXPECT_NEAR(c[9].y(), 0.5 * (-100.56 + -104.26), 1e-9);
}

TEST(Av2Map, RealLogMapCounts) {
  DTCL_REQUIRE_FIXTURE(log_dir());
  Av2Log log(log_dir());
  Av2Map m = read_av2_map(log.map_path());
  EXPECT_EQ(m.lanes.size(), 183u);
  EXPECT_EQ(m.crossings.size(), 11u);
  EXPECT_EQ(m.areas.size(), 13u);
}

TEST(Av2Map, MalformedMapsThrow) {
  DTCL_EXPECT_THROW_WITH(parse_av2_map("[1, 2]", "m.json"),
                         "m.json: not a JSON object (expected an Argoverse 2 map)");
  DTCL_EXPECT_THROW_WITH(parse_av2_map("{\"drivable_areas\": {}}", "m.json"),
                         "m.json: missing 'lane_segments'");
  DTCL_EXPECT_THROW_WITH(
      parse_av2_map("{\"lane_segments\": {\"7\": {\"id\": 7, \"left_lane_boundary\": []}}}",
                    "m.json"),
      "m.json: lane segment 7: missing 'right_lane_boundary'");
  // No pedestrian_crossings key: no crossings (av2 behaviour).
  Av2Map m = parse_av2_map("{\"lane_segments\": {}}", "m.json");
  EXPECT_TRUE(m.crossings.empty());
}

const MapInstance* find_with_vertex(const std::vector<MapInstance>& gt, int label, double x,
                                    double y) {
  for (const MapInstance& g : gt) {
    if (g.label != label) continue;
    for (const Point2& p : g.points) {
      if (std::fabs(p.x - x) < 1e-6 && std::fabs(p.y - y) < 1e-6) return &g;
    }
  }
  return nullptr;
}

TEST(Av2Gt, DummyMapByHand) {
  DTCL_REQUIRE_FIXTURE(dummy_map());
  Av2Map m = read_av2_map(dummy_map());
  // Ego at (895, -102), no rotation: patch x ∈ [865, 925], y ∈ [-117, -87].
  Pose3 ego2city = Pose3::from_wxyz({1, 0, 0, 0}, {895.0, -102.0, -19.6});
  Av2GtOptions main_rules;
  main_rules.rules = Av2GtRules::kMapTR;
  std::vector<MapInstance> gt = extract_av2_gt(m, ego2city, main_rules);
  int n[3] = {0, 0, 0};
  for (const MapInstance& g : gt) ++n[g.label];
  // Dividers: 93269421.left; 93269421.right + 93269520.left merged at their
  // shared start; 93269520.right. 93269500 has no painted marks.
  EXPECT_EQ(n[0], 3);
  const MapInstance* left = find_with_vertex(gt, 0, 873.97 - 895, -101.75 + 102);
  ASSERT_NE(left, nullptr);
  EXPECT_EQ(left->points.size(), 3u);
  const MapInstance* merged = find_with_vertex(gt, 0, 874.01 - 895, -105.15 + 102);
  ASSERT_NE(merged, nullptr);
  ASSERT_EQ(merged->points.size(), 3u);
  EXPECT_NEAR(merged->points[1].x, 874.01 - 895, 1e-9);  // the shared vertex is interior
  const MapInstance* right = find_with_vertex(gt, 0, 874.05 - 895, -108.52 + 102);
  ASSERT_NE(right, nullptr);
  EXPECT_EQ(right->points.size(), 2u);
  // Two crossings, both fully inside: closed clockwise rings of 5 vertices.
  ASSERT_EQ(n[1], 2);
  for (const MapInstance& g : gt) {
    if (g.label != 1) continue;
    ASSERT_EQ(g.points.size(), 5u);
    EXPECT_EQ(g.points.front(), g.points.back());
    double area2 = 0;
    for (size_t i = 0; i + 1 < g.points.size(); ++i) {
      area2 += g.points[i].x * g.points[i + 1].y - g.points[i + 1].x * g.points[i].y;
    }
    EXPECT_LT(area2, 0.0);  // clockwise
  }
  EXPECT_NE(find_with_vertex(gt, 1, 892.17 - 895, -99.44 + 102), nullptr);
  EXPECT_NE(find_with_vertex(gt, 1, 918.25 - 895, -98.05 + 102), nullptr);
  // The drivable area is larger than the patch: its boundary is cut by the
  // box shrunk by 0.2 m.
  EXPECT_GE(n[2], 1);
  for (const MapInstance& g : gt) {
    if (g.label != 2) continue;
    for (const Point2& p : g.points) {
      EXPECT_LE(std::fabs(p.x), 29.8 + 1e-9);
      EXPECT_LE(std::fabs(p.y), 14.8 + 1e-9);
    }
  }
}

TEST(Av2Gt, RealMapAtLidarPose) {
  DTCL_REQUIRE_FIXTURE(log_dir());
  Av2Log log(log_dir());
  Av2Map m = read_av2_map(log.map_path());
  const Pose3& pose = log.poses().at(315966265259836000);
  Av2GtOptions main_rules;
  main_rules.rules = Av2GtRules::kMapTR;
  std::vector<MapInstance> gt = extract_av2_gt(m, pose, main_rules);
  int n[3] = {0, 0, 0}, closed_crossings = 0;
  for (const MapInstance& g : gt) {
    ASSERT_GE(g.points.size(), 2u);
    ++n[g.label];
    // Crossings may reach 0.2 m past the box, the 3-D pose may move a clipped
    // vertex a few centimetres; boundaries stay inside the shrunk box.
    const double margin = g.label == 1 ? 0.2 + 0.05 : 0.05;
    for (const Point2& p : g.points) {
      ASSERT_LE(std::fabs(p.x), 30.0 + margin) << g.label;
      ASSERT_LE(std::fabs(p.y), 15.0 + margin) << g.label;
    }
    if (g.label == 1 && g.points.front() == g.points.back()) ++closed_crossings;
  }
  EXPECT_GT(n[0], 0);
  EXPECT_GT(n[1], 0);
  EXPECT_GT(n[2], 0);
  EXPECT_GT(closed_crossings, 0);
  // A configured class list selects and relabels.
  Av2GtOptions opt = main_rules;
  opt.classes = {"boundary", "lane_centerline"};
  std::vector<MapInstance> only = extract_av2_gt(m, pose, opt);
  EXPECT_EQ(static_cast<int>(only.size()), n[2]);
  for (const MapInstance& g : only) EXPECT_EQ(g.label, 0);
}

}  // namespace
}  // namespace dtcl::data::av2
