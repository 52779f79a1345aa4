// MapTRv2's divider rules (av2_lane_paths.h) on hand-made maps. Every map
// is JSON text read by parse_av2_map, so the lane order is the file order.
// The ego sits at the city origin with no rotation, so ego = city and the
// patch is x ∈ [-30, 30], y ∈ [-15, 15]. Lanes travelling +x have their left
// boundary above (larger y) the right one.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

#include "data/av2/av2_gt.h"
#include "data/av2/av2_lane_paths.h"
#include "data/av2/av2_map.h"

namespace dtcl::data::av2 {
namespace {

using Pts = std::vector<std::array<double, 2>>;

struct Lane {
  int64_t id;
  Pts left, right;
  std::optional<int64_t> left_nb, right_nb;
  std::vector<int64_t> pred, succ;
  bool intersection = false;
};

nlohmann::ordered_json points(const Pts& pts) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const auto& p : pts) a.push_back({{"x", p[0]}, {"y", p[1]}, {"z", 0.0}});
  return a;
}

Av2Map make_map(const std::vector<Lane>& lanes) {
  nlohmann::ordered_json ls = nlohmann::ordered_json::object();
  for (const Lane& l : lanes) {
    nlohmann::ordered_json nb_l = nullptr, nb_r = nullptr;
    if (l.left_nb) nb_l = *l.left_nb;
    if (l.right_nb) nb_r = *l.right_nb;
    ls[std::to_string(l.id)] = {{"id", l.id},
                                {"is_intersection", l.intersection},
                                {"lane_type", "VEHICLE"},
                                {"left_lane_boundary", points(l.left)},
                                {"left_lane_mark_type", "SOLID_YELLOW"},
                                {"right_lane_boundary", points(l.right)},
                                {"right_lane_mark_type", "DASHED_WHITE"},
                                {"left_neighbor_id", nb_l},
                                {"right_neighbor_id", nb_r},
                                {"predecessors", l.pred},
                                {"successors", l.succ}};
  }
  nlohmann::ordered_json root = {{"lane_segments", ls}};
  return parse_av2_map(root.dump(), "hand-made map");
}

std::vector<Polyline> dividers(const Av2Map& m) {
  Av2GtOptions opt;
  opt.classes = {"divider"};
  std::vector<Polyline> out;
  for (MapInstance& g : extract_av2_gt(m, Pose3::from_wxyz({1, 0, 0, 0}, {0, 0, 0}), opt)) {
    out.push_back(std::move(g.points));
  }
  return out;
}

std::vector<int64_t> ids(const std::vector<PathLine>& lines) {
  std::vector<int64_t> out;
  for (const PathLine& l : lines) out.push_back(l.id);
  return out;
}

DividerCandidates candidates(const Av2Map& m) {
  return maptrv2_divider_candidates(m.lanes_in_file_order());
}

void expect_line(const Polyline& got, const Pts& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_NEAR(got[i].x, want[i][0], 1e-9) << i;
    EXPECT_NEAR(got[i].y, want[i][1], 1e-9) << i;
  }
}

// Two opposite lanes on a 40 m two-way road, naming each other as left
// neighbour with exactly reversed left boundaries (the real AV2 convention).
Lane eastbound() { return {1, {{-20, 0}, {20, 0}}, {{-20, -3.5}, {20, -3.5}}, 2, {}, {}, {}}; }
Lane westbound() { return {2, {{20, 0}, {-20, 0}}, {{20, 3.5}, {-20, 3.5}}, 1, {}, {}, {}}; }

TEST(Av2DividersV2, TwoWayCentreLineIsALoopAndYieldsNothing) {
  const Av2Map m = make_map({eastbound(), westbound()});
  // Both left boundaries enter LEFT (no lane has a right neighbour, so no
  // de-duplication); the graph has edges (-20,0)→(20,0) and back, so both
  // nodes have in-degree 1: no root, no path.
  const DividerCandidates c = candidates(m);
  EXPECT_EQ(ids(c.left), (std::vector<int64_t>{1, 2}));
  EXPECT_TRUE(c.right.empty());
  EXPECT_TRUE(maptrv2_paths(c.left).empty());
  EXPECT_TRUE(dividers(m).empty());
  // The MapTR main rules take painted boundaries: the shared centre line
  // (once, after the union) and both painted outer boundaries are dividers.
  Av2GtOptions main_opt;
  main_opt.rules = Av2GtRules::kMapTR;
  main_opt.classes = {"divider"};
  EXPECT_EQ(extract_av2_gt(m, Pose3::from_wxyz({1, 0, 0, 0}, {0, 0, 0}), main_opt).size(), 3u);
}

TEST(Av2DividersV2, SecondLaneOfATwoWayRoadKeepsItsLeftBoundary) {
  // Lane 3 runs east right of lane 1 (1.right == 3.left). LEFT = {1, 2, 3};
  // RIGHT = {1}, emptied because lane 2 (and 3) names 1 as left neighbour.
  // The centre line still loops; 3's left boundary is a root → leaf path.
  Lane a = eastbound();
  a.right_nb = 3;
  const Lane c3{3, {{-20, -3.5}, {20, -3.5}}, {{-20, -7}, {20, -7}}, 1, {}, {}, {}};
  const Av2Map m = make_map({a, westbound(), c3});
  const DividerCandidates c = candidates(m);
  EXPECT_EQ(ids(c.left), (std::vector<int64_t>{1, 2, 3}));
  EXPECT_TRUE(c.right.empty());
  const auto d = dividers(m);
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-20, -3.5}, {20, -3.5}});
}

TEST(Av2DividersV2, SameDirectionPairKeepsTheSharedLineOnce) {
  // 1 (left lane) names 2 as right neighbour, 2 names 1 as left neighbour:
  // 1's right boundary leaves RIGHT because 2 names 1 as left neighbour.
  const Lane l1{1, {{-20, 3.5}, {20, 3.5}}, {{-20, 0}, {20, 0}}, {}, 2, {}, {}};
  const Lane l2{2, {{-20, 0}, {20, 0}}, {{-20, -3.5}, {20, -3.5}}, 1, {}, {}, {}};
  const Av2Map m = make_map({l1, l2});
  const DividerCandidates c = candidates(m);
  EXPECT_EQ(ids(c.left), (std::vector<int64_t>{2}));
  EXPECT_TRUE(c.right.empty());
  const auto d = dividers(m);
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-20, 0}, {20, 0}});
}

TEST(Av2DividersV2, ARightBoundaryGoesWhenAnyLaneNamesItsLaneAsLeftNeighbour) {
  // 1's right neighbour is 7 (absent). Lane 3, 6.5 m away, names 1 as its
  // left neighbour: MapTRv2 does not check that 1 names 3 back, so 1's right
  // boundary (y = 0) leaves RIGHT and only 3's left boundary (y = 10) stays.
  const Lane l1{1, {{-20, 3.5}, {20, 3.5}}, {{-20, 0}, {20, 0}}, {}, 7, {}, {}};
  const Lane l3{3, {{-20, 10}, {20, 10}}, {{-20, 6.5}, {20, 6.5}}, 1, {}, {}, {}};
  auto d = dividers(make_map({l1, l3}));
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-20, 10}, {20, 10}});
  // Without lane 3's link, lane 1's right boundary is the divider.
  Lane unlinked = l3;
  unlinked.left_nb.reset();
  d = dividers(make_map({l1, unlinked}));
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-20, 0}, {20, 0}});
}

TEST(Av2DividersV2, ALeftBoundaryGoesWhenAKeptRightLaneNamesIt) {
  // 1 names 2 as right neighbour; 2 names 5 (absent), not 1, as left
  // neighbour. RIGHT keeps 1 (no LEFT lane names 1), then 2's left boundary
  // leaves LEFT because 1 (still in RIGHT) names 2: 1's copy is the one kept
  // (2's is drawn 0.5 m off to tell them apart).
  const Lane l1{1, {{-20, 3.5}, {20, 3.5}}, {{-20, 0}, {20, 0}}, {}, 2, {}, {}};
  const Lane l2{2, {{-20, -0.5}, {20, -0.5}}, {{-20, -4}, {20, -4}}, 5, {}, {}, {}};
  const Av2Map m = make_map({l1, l2});
  const DividerCandidates c = candidates(m);
  EXPECT_TRUE(c.left.empty());
  EXPECT_EQ(ids(c.right), (std::vector<int64_t>{1}));
  const auto d = dividers(m);
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-20, 0}, {20, 0}});
}

// Three lanes east along a kinked road, each with an (absent) left
// neighbour, listed out of travel order. 12 → 13 leaves a 0.5 m gap.
std::vector<Lane> chain(bool linked) {
  Lane l11{11, {{-40, 0}, {-10, 0}}, {{-40, -3.5}, {-10, -3.5}}, 99, {}, {}, {}};
  Lane l12{12, {{-10, 0}, {10, 2}}, {{-10, -3.5}, {10, -1.5}}, 99, {}, {}, {}};
  Lane l13{13, {{10.5, 2}, {40, 2}}, {{10.5, -1.5}, {40, -1.5}}, 99, {}, {}, {}};
  if (linked) {
    l11.succ = {12};
    l12.pred = {11};
    l12.succ = {13};
    l13.pred = {12};
  }
  return {l13, l12, l11};
}

TEST(Av2DividersV2, ChainOfThreeLanesIsOnePath) {
  // Graph: 13's own edge (10.5,2)→(40,2), and its predecessor 12 adds
  // (10,2)→(10.5,2), bridging the gap; 12's edge
  // (-10,0)→(10,2); 11's (-40,0)→(-10,0) (the links 11 ↔ 12 add a self-loop
  // at (-10,0), which has in-degree 2 anyway). The only root is (-40,0):
  // one path (-40,0) (-10,0) (10,2) (10.5,2) (40,2). simplify(0.2) drops
  // (10.5,2), which lies on (10,2)–(40,2); clipping at x = ±30 gives the
  // divider below, 20 + √404 + 20 m long.
  const auto d = dividers(make_map(chain(true)));
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-30, 0}, {-10, 0}, {10, 2}, {30, 2}});
}

TEST(Av2DividersV2, UnlinkedChainSplitsAtTheGap) {
  // Without the links 13 is a path of its own. Roots come in the order
  // their nodes first appear: 13 is listed first, so its path comes first.
  const auto d = dividers(make_map(chain(false)));
  ASSERT_EQ(d.size(), 2u);
  expect_line(d[0], {{10.5, 2}, {30, 2}});
  expect_line(d[1], {{-30, 0}, {-10, 0}, {10, 2}});
}

TEST(Av2DividersV2, LeftAndRightListsAreSeparateGraphs) {
  // 1's left boundary ends where 2's right boundary starts; they are in
  // different lists, so they are not chained: LEFT's path, then RIGHT's.
  const Lane l1{1, {{-20, 5}, {0, 5}}, {{-20, 1.5}, {0, 1.5}}, 9, {}, {}, {}};
  const Lane l2{2, {{0, 8.5}, {20, 8.5}}, {{0, 5}, {20, 5}}, {}, 8, {}, {}};
  const auto d = dividers(make_map({l2, l1}));
  ASSERT_EQ(d.size(), 2u);
  expect_line(d[0], {{-20, 5}, {0, 5}});
  expect_line(d[1], {{0, 5}, {20, 5}});
}

TEST(Av2DividersV2, BranchGivesOnePathPerLeafInEdgeOrder) {
  // 1 splits into 2 (straight on) and 3 (bearing right). The successor links
  // of 1 only add a self-loop at (0,0); 3 is listed before 2, so the edge
  // (0,0)→(25,-6) comes first and so does its path. The straight path loses
  // its middle vertex to simplify(0.2). The buffers overlap along the first
  // 25 m and a few metres past the fork (IoU ≈ 0.4 < 0.9), so both stay.
  const Lane l1{1, {{-25, 0}, {0, 0}}, {{-25, -3.5}, {0, -3.5}}, 9, {}, {}, {2, 3}};
  const Lane l2{2, {{0, 0}, {25, 0}}, {{0, -3.5}, {25, -3.5}}, 9, {}, {1}, {}};
  const Lane l3{3, {{0, 0}, {25, -6}}, {{0, -3.5}, {25, -9.5}}, 9, {}, {1}, {}};
  const auto d = dividers(make_map({l1, l3, l2}));
  ASSERT_EQ(d.size(), 2u);
  expect_line(d[0], {{-25, 0}, {0, 0}, {25, -6}});
  expect_line(d[1], {{-25, 0}, {25, 0}});
}

TEST(Av2DividersV2, APathThatReachesNoLeafYieldsNothing) {
  // A lollipop: 1 leads into the loop 2 → 3 → back to (0,-10). (-20,-10) is
  // a root, but every node has a successor, so there is no leaf to reach.
  const Lane l1{1, {{-20, -10}, {0, -10}}, {{-20, -13.5}, {0, -13.5}}, 9, {}, {}, {}};
  const Lane l2{
      2, {{0, -10}, {10, -10}, {10, 0}}, {{0, -13.5}, {13.5, -13.5}, {13.5, 0}}, 9, {}, {}, {}};
  const Lane l3{3, {{10, 0}, {0, 0}, {0, -10}}, {{13.5, 3.5}, {-3.5, 3.5}, {-3.5, -10}}, 9, {}, {},
                {}};
  EXPECT_TRUE(dividers(make_map({l1, l2, l3})).empty());
  // Without 3 the path ends at (10,0).
  const auto d = dividers(make_map({l1, l2}));
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-20, -10}, {10, -10}, {10, 0}});
}

TEST(Av2DividersV2, PointsEqualAfterRoundingMakeASelfLoopThatHidesTheStart) {
  // -19.9996 rounds to -20.000: the edge (-20,0)→(-20,0) is a self-loop, so
  // the first node has in-degree 1 and is no root; nothing else is either.
  Lane l{1, {{-20, 0}, {-19.9996, 0}, {20, 0}}, {{-20, -3.5}, {20, -3.5}}, 9, {}, {}, {}};
  EXPECT_TRUE(dividers(make_map({l})).empty());
  l.left[1] = {-19.99, 0};
  const auto d = dividers(make_map({l}));
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-20, 0}, {20, 0}});  // simplify drops the collinear vertex
}

TEST(Av2DividersV2, OnlyValidLanePolygonsMeetingThePatchCount) {
  // A bow-tie lane (its boundaries cross) has an invalid polygon; a lane
  // 40 m ahead does not meet the patch; an intersection lane is skipped.
  const Lane bowtie{1, {{-20, 0}, {20, -3.5}}, {{-20, -3.5}, {20, 0}}, 9, {}, {}, {}};
  const Lane far{2, {{40, 0}, {60, 0}}, {{40, -3.5}, {60, -3.5}}, 9, {}, {}, {}};
  Lane junction{3, {{-20, 10}, {20, 10}}, {{-20, 6.5}, {20, 6.5}}, 9, {}, {}, {}};
  junction.intersection = true;
  EXPECT_TRUE(dividers(make_map({bowtie, far, junction})).empty());
  junction.intersection = false;
  EXPECT_EQ(dividers(make_map({bowtie, far, junction})).size(), 1u);
}

TEST(Av2DividersV2, NearDuplicateOfAnEarlierDividerIsDropped) {
  // LEFT's y = 0 line comes first; RIGHT's line 5 cm above has 1 m buffers
  // overlapping 40 × 1.95 of 40 × 2.05 m² (IoU 0.95 ≥ 0.9): dropped. At
  // 0.5 m apart the IoU is 40 × 1.5 / (40 × 2.5) = 0.6: both stay.
  const Lane l1{1, {{-20, 0}, {20, 0}}, {{-20, -3.5}, {20, -3.5}}, 9, {}, {}, {}};
  Lane l2{2, {{-20, 3.55}, {20, 3.55}}, {{-20, 0.05}, {20, 0.05}}, {}, 8, {}, {}};
  auto d = dividers(make_map({l2, l1}));
  ASSERT_EQ(d.size(), 1u);
  expect_line(d[0], {{-20, 0}, {20, 0}});
  l2.right = {{-20, 0.5}, {20, 0.5}};
  d = dividers(make_map({l2, l1}));
  ASSERT_EQ(d.size(), 2u);
  expect_line(d[1], {{-20, 0.5}, {20, 0.5}});
}

TEST(Av2DividersV2, LaneOrderIsTheFileOrder) {
  const Av2Map m = make_map(chain(false));
  EXPECT_EQ(m.lane_order, (std::vector<int64_t>{13, 12, 11}));
  std::vector<int64_t> walked;
  for (const LaneSegment* l : m.lanes_in_file_order()) walked.push_back(l->id);
  EXPECT_EQ(walked, (std::vector<int64_t>{13, 12, 11}));
}

}  // namespace
}  // namespace dtcl::data::av2
