// MapTRv2 ground-truth rules on the av2-api dummy map (expected vectors
// derived by hand from the JSON; identity rotation, so ego = city − t) and on
// the real PIT log map.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iterator>
#include <utility>

#include "av2_fixture_paths.h"
#include "core/error.h"
#include "data/av2/av2_gt.h"
#include "data/av2/av2_log.h"
#include "data/av2/av2_map.h"

namespace dtcl::data::av2 {
namespace {

std::string dummy_map() { return test::av2_dummy_map(); }
std::string log_dir() { return test::av2_val_log_dir(); }

std::vector<const MapInstance*> of_label(const std::vector<MapInstance>& gt, int label) {
  std::vector<const MapInstance*> out;
  for (const MapInstance& g : gt) {
    if (g.label == label) out.push_back(&g);
  }
  return out;
}

void expect_point(const Point2& p, double x, double y) {
  EXPECT_NEAR(p.x, x, 1e-6);
  EXPECT_NEAR(p.y, y, 1e-6);
}

TEST(Av2GtV2, RuleNames) {
  EXPECT_EQ(parse_av2_gt_rules("maptrv2", "k"), Av2GtRules::kMapTRv2);
  EXPECT_EQ(parse_av2_gt_rules("maptr", "k"), Av2GtRules::kMapTR);
  DTCL_EXPECT_THROW_WITH(parse_av2_gt_rules("v3", "data.av2.gt_rules"),
                         "data.av2.gt_rules: expected 'maptrv2' or 'maptr', got 'v3'");
  EXPECT_EQ(Av2GtOptions{}.rules, Av2GtRules::kMapTRv2);
}

TEST(Av2GtV2, DummyMapByHand) {
  DTCL_REQUIRE_FIXTURE(dummy_map());
  Av2Map m = read_av2_map(dummy_map());
  // Ego at (895, -102), no rotation: patch x ∈ [865, 925], y ∈ [-117, -87].
  Pose3 ego2city = Pose3::from_wxyz({1, 0, 0, 0}, {895.0, -102.0, -19.6});
  Av2GtOptions opt;
  opt.classes = {"divider", "ped_crossing", "boundary", "centerline"};
  std::vector<MapInstance> gt = extract_av2_gt(m, ego2city, opt);

  // Dividers (av2_lane_paths.h): 93269421 names 93269520 as its right
  // neighbour, 93269520 names 93269421 as its left neighbour and 93269458
  // (absent) as its right one. LEFT = {520's left}, RIGHT = {421's right,
  // 520's right}; 421's right boundary leaves RIGHT because 520 names 421 as
  // left neighbour, so the shared line is 520's copy, which ends at y =
  // -104.2 (421's copy ends at -104.26). LEFT's path comes first. 93269500 is
  // an intersection. Mark types are ignored (the main rules also take
  // 93269421's painted left boundary).
  auto div = of_label(gt, 0);
  ASSERT_EQ(div.size(), 2u);
  ASSERT_EQ(div[0]->points.size(), 2u);
  expect_point(div[0]->points[0], 874.01 - 895, -105.15 + 102);
  expect_point(div[0]->points[1], 890.58 - 895, -104.2 + 102);
  ASSERT_EQ(div[1]->points.size(), 2u);
  expect_point(div[1]->points[0], 874.05 - 895, -108.52 + 102);
  expect_point(div[1]->points[1], 890.84 - 895, -107.69 + 102);

  // Crossings: 6310407 runs along y, 6310421 along x — they do not overlap,
  // so both stay; each is a closed counter-clockwise ring of 5 vertices.
  auto pc = of_label(gt, 1);
  ASSERT_EQ(pc.size(), 2u);
  for (const MapInstance* g : pc) {
    ASSERT_EQ(g->points.size(), 5u);
    EXPECT_EQ(g->points.front(), g->points.back());
    double area2 = 0;
    for (size_t i = 0; i + 1 < g->points.size(); ++i) {
      area2 += g->points[i].x * g->points[i + 1].y - g->points[i + 1].x * g->points[i].y;
    }
    EXPECT_GT(area2, 0.0);
  }

  // Centrelines: 93269421 → 93269500 chain (421's centre ends where 500's
  // starts, at the mean of (890.29, -100.56) and (890.58, -104.26)); 93269520
  // alone (successor absent).
  auto cl = of_label(gt, 3);
  ASSERT_EQ(cl.size(), 2u);
  expect_point(cl[0]->points.front(), 0.5 * (873.97 + 874.01) - 895,
               0.5 * (-101.75 - 105.15) + 102);
  expect_point(cl[0]->points.back(), 0.5 * (920.68 + 920.73) - 895, 0.5 * (-99.53 - 103.09) + 102);
  bool through_joint = false;
  for (const Point2& p : cl[0]->points) {
    if (std::fabs(p.x - (890.435 - 895)) < 1e-6 && std::fabs(p.y - (-102.41 + 102)) < 1e-6) {
      through_joint = true;
    }
  }
  EXPECT_TRUE(through_joint);
  expect_point(cl[1]->points.front(), 0.5 * (874.01 + 874.05) - 895,
               0.5 * (-105.15 - 108.52) + 102);
  expect_point(cl[1]->points.back(), 0.5 * (890.58 + 890.84) - 895, 0.5 * (-104.2 - 107.69) + 102);
  // 520's boundaries are straight: simplify(0.2) leaves its two end points.
  EXPECT_EQ(cl[1]->points.size(), 2u);

  // Boundary is the same as under the main rules.
  Av2GtOptions main_opt = opt;
  main_opt.rules = Av2GtRules::kMapTR;
  std::vector<MapInstance> main_gt = extract_av2_gt(m, ego2city, main_opt);
  auto b2 = of_label(gt, 2), b1 = of_label(main_gt, 2);
  ASSERT_EQ(b2.size(), b1.size());
  for (size_t i = 0; i < b1.size(); ++i) EXPECT_EQ(b2[i]->points, b1[i]->points);
  EXPECT_TRUE(of_label(main_gt, 3).empty());  // no centreline under the main rules
}

TEST(Av2GtV2, OverlappingParallelCrossingsMerge) {
  // Two 4 m wide crossings along y that overlap by 2 m in x, plus one along
  // x crossing both: the parallel pair merges, the perpendicular one stays.
  auto crossing = [](int64_t id, double x0, double y0, double x1, double y1, double w) {
    PedestrianCrossing c;
    c.id = id;
    c.edge1 = {{x0, y0, 0}, {x1, y1, 0}};
    c.edge2 = {{x0 + w, y0, 0}, {x1 + w, y1, 0}};
    return c;
  };
  Av2Map m;
  m.crossings[1] = crossing(1, 0, -10, 0, 10, 4);
  m.crossings[2] = crossing(2, 2, -10, 2, 10, 4);
  PedestrianCrossing c3;
  c3.id = 3;
  c3.edge1 = {{-10, 0, 0}, {10, 0, 0}};
  c3.edge2 = {{-10, 3, 0}, {10, 3, 0}};
  m.crossings[3] = c3;
  Pose3 ego = Pose3::from_wxyz({1, 0, 0, 0}, {0, 0, 0});
  Av2GtOptions opt;
  opt.classes = {"ped_crossing"};
  std::vector<MapInstance> gt = extract_av2_gt(m, ego, opt);
  ASSERT_EQ(gt.size(), 2u);
  // Merged: x ∈ [0, 6], y ∈ [-10, 10]; a closed ring of the 4 corners plus
  // the 4 vertices the union keeps on the long sides (x = 2, 4).
  double xmin = 1e9, xmax = -1e9;
  for (const Point2& p : gt[0].points) {
    xmin = std::min(xmin, p.x);
    xmax = std::max(xmax, p.x);
  }
  EXPECT_NEAR(xmin, 0.0, 1e-9);
  EXPECT_NEAR(xmax, 6.0, 1e-9);
  EXPECT_EQ(gt[0].points.size(), 9u);
  EXPECT_EQ(gt[0].points.front(), gt[0].points.back());
  // The perpendicular crossing is cut by the box shrunk by 0.2 m: x ∈ ±10
  // stays inside, so it is whole.
  EXPECT_EQ(gt[1].points.size(), 5u);
  // Under the main rules nothing merges.
  opt.rules = Av2GtRules::kMapTR;
  EXPECT_EQ(extract_av2_gt(m, ego, opt).size(), 3u);
}

TEST(Av2GtV2, RealMapEveryClassInsideRange) {
  DTCL_REQUIRE_FIXTURE(log_dir());
  Av2Log log(log_dir());
  Av2Map m = read_av2_map(log.map_path());
  const Pose3& pose = log.poses().at(315966265259836000);
  Av2GtOptions opt;
  opt.classes = {"divider", "ped_crossing", "boundary", "centerline"};
  std::vector<MapInstance> gt = extract_av2_gt(m, pose, opt);
  int n[4] = {0, 0, 0, 0}, closed_crossings = 0;
  for (const MapInstance& g : gt) {
    ASSERT_GE(g.points.size(), 2u);
    ++n[g.label];
    // Clipping is 2-D, the pose 3-D: a clipped vertex may move a few cm.
    for (const Point2& p : g.points) {
      ASSERT_LE(std::fabs(p.x), 30.0 + 0.05) << g.label;
      ASSERT_LE(std::fabs(p.y), 15.0 + 0.05) << g.label;
    }
    if (g.label == 1 && g.points.front() == g.points.back()) ++closed_crossings;
  }
  for (int k = 0; k < 4; ++k) EXPECT_GT(n[k], 0) << k;
  EXPECT_GT(closed_crossings, 0);
  // No two kept dividers are the same line.
  for (size_t i = 0; i < gt.size(); ++i) {
    for (size_t j = i + 1; j < gt.size(); ++j) {
      if (gt[i].label == 0 && gt[j].label == 0) {
        EXPECT_NE(gt[i].points, gt[j].points);
      }
    }
  }
}

double length(const Polyline& l) {
  double s = 0;
  for (size_t i = 0; i + 1 < l.size(); ++i)
    s += std::hypot(l[i + 1].x - l[i].x, l[i + 1].y - l[i].y);
  return s;
}

TEST(Av2GtV2, RealMapDividersAtTheLogsPoses) {
  // The real PIT map at its log's poses. How the numbers were derived:
  // at both lidar sweeps (…259836000, …360032000) 13 lane polygons meet the
  // patch; the non-intersection ones with neighbours put 9 left boundaries
  // in LEFT and 3 right boundaries in RIGHT, and RIGHT empties (38133153,
  // 38114433 and 38114404 name 38133156, 38114426 and 38114349 as left
  // neighbours). Six of LEFT are the two-way centre line, named from both
  // sides with exactly reversed copies (38133156 → 38114426 → 38114349 one
  // way, 38114436 → 38114432 → 38110982 the other): a loop, no divider. The
  // other three are the lane line between the two lanes going the ego's way,
  // chained through successor links 38133153 → 38114433 → 38114404: one
  // path, 4 points, straight to within 0.2 m (simplify
  // keeps its ends), cut by the patch's rear edge (x = -30 in the city-frame
  // clip, -30.03 after the 3-D pose), ending at 38114404's last left-boundary
  // point (5225.39, 2382.69, z). So: one divider per pose, ending there. Its
  // length, and those at six more poses spread over the log, are from an
  // independent transliteration of MapTRv2's converter (shapely 1.8.5,
  // networkx 2.8.8) run on the same JSON and poses; dtcl matches it at all
  // of the log's 271 poses taken every 10th (0.2 mm worst Chamfer).
  DTCL_REQUIRE_FIXTURE(log_dir());
  Av2Log log(log_dir());
  Av2Map m = read_av2_map(log.map_path());
  const std::pair<int64_t, double> expected[] = {
      {315966265259836000, 32.8055}, {315966265360032000, 32.7363}, {315966254172412940, 28.8520},
      {315966256837425441, 55.7248}, {315966259487425437, 42.3475}, {315966262142441192, 34.4069},
      {315966264799927212, 32.9129}, {315966267449927220, 28.3670}};
  const LaneSegment* last = m.lane(38114404);
  ASSERT_NE(last, nullptr);
  for (size_t k = 0; k < std::size(expected); ++k) {
    const auto& [ts, len] = expected[k];
    SCOPED_TRACE(ts);
    const Pose3& pose = log.poses().at(ts);
    Av2GtOptions opt;
    opt.classes = {"divider"};
    const std::vector<MapInstance> gt = extract_av2_gt(m, pose, opt);
    ASSERT_EQ(gt.size(), 1u);
    EXPECT_NEAR(length(gt[0].points), len, 1e-3);
    if (k < 2) {  // the two lidar sweeps, derived by hand above
      const Eigen::Vector3d end = pose.inverse() * last->left_boundary.back();
      expect_point(gt[0].points.back(), end.x(), end.y());
      EXPECT_NEAR(gt[0].points.front().x, -30.03, 0.01);
    }
  }
}

}  // namespace
}  // namespace dtcl::data::av2
