// MapTR ground truth from small hand-written map-expansion files; every
// expected vector below is derived by hand in the comments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "data/map/geos_context.h"
#include "data/map/nusc_map.h"
#include "test_paths.h"

namespace dtcl::data::map {
namespace {

// Builds a map-expansion JSON: nodes are numbered n0, n1, ...; every line /
// polygon gets its own nodes.
struct MapWriter {
  std::ostringstream nodes, lines, polys;
  std::ostringstream layer[5];
  int n = 0, nl = 0, np = 0;
  std::string version = "1.3";

  std::string node_list(const Polyline& pts) {
    std::string s = "[";
    for (size_t i = 0; i < pts.size(); ++i) {
      const std::string tok = "n" + std::to_string(n++);
      if (n > 1) nodes << ",";
      nodes << "{\"token\":\"" << tok << "\",\"x\":" << pts[i].x << ",\"y\":" << pts[i].y << "}";
      s += (i ? ",\"" : "\"") + tok + "\"";
    }
    return s + "]";
  }
  void sep(std::ostringstream& o) {
    if (o.tellp() > 0) o << ",";
  }
  void line(int l, const Polyline& pts) {
    const std::string tok = "l" + std::to_string(nl++);
    const std::string nodes_json = node_list(pts);
    sep(lines);
    lines << "{\"token\":\"" << tok << "\",\"node_tokens\":" << nodes_json << "}";
    sep(layer[l]);
    layer[l] << "{\"token\":\"r" << tok << "\",\"line_token\":\"" << tok << "\"}";
  }
  void polygon(int l, const Polyline& ext, const std::vector<Polyline>& holes = {}) {
    const std::string tok = "p" + std::to_string(np++);
    std::string h = "[";
    for (size_t i = 0; i < holes.size(); ++i)
      h += (i ? "," : "") + std::string("{\"node_tokens\":") + node_list(holes[i]) + "}";
    h += "]";
    const std::string e = node_list(ext);
    sep(polys);
    polys << "{\"token\":\"" << tok << "\",\"exterior_node_tokens\":" << e << ",\"holes\":" << h
          << "}";
    sep(layer[l]);
    layer[l] << "{\"token\":\"r" << tok << "\",\"polygon_token\":\"" << tok << "\"}";
  }
  std::string json() const {
    static const char* names[] = {"road_divider", "lane_divider", "ped_crossing", "road_segment",
                                  "lane"};
    std::ostringstream o;
    o << "{\"version\":\"" << version << "\",\"canvas_edge\":[500,500],\"node\":[" << nodes.str()
      << "],\"line\":[" << lines.str() << "],\"polygon\":[" << polys.str() << "]";
    for (int l = 0; l < 5; ++l) o << ",\"" << names[l] << "\":[" << layer[l].str() << "]";
    o << ",\"walkway\":[],\"connectivity\":{}}";
    return o.str();
  }
};

Polyline rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// Patch centred at (100, 100), angle 0: local = global - (100, 100),
// x ∈ [-15, 15], y ∈ [-30, 30].
constexpr double kC = 100.0;

TEST(MapNuscGt, DividerCrossingThePatchEdge) {
  MapWriter w;
  // Global (90,100) → (120,100): local (-10,0) → (20,0), cut at x = 15.
  w.line(NuscMap::kLaneDivider, {{90, 100}, {120, 100}});
  NuscMap m = NuscMap::parse(w.json(), "mem");
  auto gt = m.extract_gt(kC, kC, 0.0, MapGtOptions{});
  ASSERT_EQ(gt.size(), 1u);
  EXPECT_EQ(gt[0].label, 0);
  ASSERT_EQ(gt[0].points.size(), 2u);
  EXPECT_DOUBLE_EQ(gt[0].points[0].x, -10.0);
  EXPECT_DOUBLE_EQ(gt[0].points[0].y, 0.0);
  EXPECT_DOUBLE_EQ(gt[0].points[1].x, 15.0);
  EXPECT_DOUBLE_EQ(gt[0].points[1].y, 0.0);
}

TEST(MapNuscGt, RotatedPatchMapsToLidarFrame) {
  MapWriter w;
  // Angle 90°: local = R(-90°)(p - c) = (dy, -dx). The line (100,90) →
  // (100,130) becomes (-10,0) → (30,0); the 30 m side now spans local x,
  // so it is cut at x = 15.
  w.line(NuscMap::kRoadDivider, {{100, 90}, {100, 130}});
  NuscMap m = NuscMap::parse(w.json(), "mem");
  auto gt = m.extract_gt(kC, kC, 90.0, MapGtOptions{});
  ASSERT_EQ(gt.size(), 1u);
  ASSERT_EQ(gt[0].points.size(), 2u);
  EXPECT_NEAR(gt[0].points[0].x, -10.0, 1e-9);
  EXPECT_NEAR(gt[0].points[0].y, 0.0, 1e-9);
  EXPECT_NEAR(gt[0].points[1].x, 15.0, 1e-9);
  EXPECT_NEAR(gt[0].points[1].y, 0.0, 1e-9);
}

bool contains(const Polyline& ring, const Point2& p) {
  return std::find(ring.begin(), ring.end(), p) != ring.end();
}

TEST(MapNuscGt, OverlappingCrossingsMergeIntoOneClockwiseRing) {
  MapWriter w;
  // A = [-5,5]×[-5,0], B = [0,10]×[-3,3] (local). Union outline:
  // (-5,-5) (5,-5) (5,-3) (10,-3) (10,3) (0,3) (0,0) (-5,0); area
  // 50 + 60 - 15 = 95. Inside the +0.2 m box → one closed ring.
  w.polygon(NuscMap::kPedCrossing, rect(95, 95, 105, 100));
  w.polygon(NuscMap::kPedCrossing, rect(100, 97, 110, 103));
  NuscMap m = NuscMap::parse(w.json(), "mem");
  auto gt = m.extract_gt(kC, kC, 0.0, MapGtOptions{});
  ASSERT_EQ(gt.size(), 1u);
  EXPECT_EQ(gt[0].label, 1);
  const Polyline& r = gt[0].points;
  ASSERT_EQ(r.size(), 9u);
  EXPECT_EQ(r.front(), r.back());
  EXPECT_DOUBLE_EQ(signed_area(r), -95.0);  // clockwise
  for (Point2 p : Polyline{{-5, -5}, {5, -5}, {5, -3}, {10, -3}, {10, 3}, {0, 3}, {0, 0}, {-5, 0}})
    EXPECT_TRUE(contains(r, p)) << p.x << "," << p.y;
}

TEST(MapNuscGt, CrossingCutByThePatchStaysClosed) {
  MapWriter w;
  // Local [-5,5]×[25,35] → clipped to y ≤ 30; the patch edge is inside the
  // enlarged box, so the ring stays closed: 4 corners + closing vertex.
  w.polygon(NuscMap::kPedCrossing, rect(95, 125, 105, 135));
  NuscMap m = NuscMap::parse(w.json(), "mem");
  auto gt = m.extract_gt(kC, kC, 0.0, MapGtOptions{});
  ASSERT_EQ(gt.size(), 1u);
  EXPECT_EQ(gt[0].points.size(), 5u);
  EXPECT_EQ(gt[0].points.front(), gt[0].points.back());
  EXPECT_DOUBLE_EQ(signed_area(gt[0].points), -50.0);
  EXPECT_TRUE(contains(gt[0].points, Point2{5, 30}));
}

TEST(MapNuscGt, RoadWithAHoleGivesClockwiseExteriorAndCounterClockwiseHole) {
  MapWriter w;
  // Road [-10,10]×[-20,20] with hole [-2,2]×[-2,2], inside the −0.2 m box.
  // Hole written clockwise and exterior counter-clockwise: both flipped.
  Polyline hole{{98, 98}, {98, 102}, {102, 102}, {102, 98}};
  w.polygon(NuscMap::kRoadSegment, rect(90, 80, 110, 120), {hole});
  NuscMap m = NuscMap::parse(w.json(), "mem");
  auto gt = m.extract_gt(kC, kC, 0.0, MapGtOptions{});
  ASSERT_EQ(gt.size(), 2u);
  EXPECT_EQ(gt[0].label, 2);
  EXPECT_EQ(gt[1].label, 2);
  EXPECT_EQ(gt[0].points.size(), 5u);
  EXPECT_EQ(gt[0].points.front(), gt[0].points.back());
  EXPECT_DOUBLE_EQ(signed_area(gt[0].points), -800.0);
  EXPECT_EQ(gt[1].points.size(), 5u);
  EXPECT_DOUBLE_EQ(signed_area(gt[1].points), 16.0);
}

TEST(MapNuscGt, RoadAndLaneUnionCutByTheShrunkBoxIsOpen) {
  MapWriter w;
  // Road [-5,5]×[-40,0] and lane [-5,5]×[-1,10] (local): union
  // [-5,5]×[-40,10] → patch cut at y = -30 → the -0.2 m box removes the
  // bottom edge at y = -30: one open polyline in clockwise direction. The
  // overlay keeps the nodes where the outlines met (y = -1 and y = 0).
  w.polygon(NuscMap::kRoadSegment, rect(95, 60, 105, 100));
  w.polygon(NuscMap::kLane, rect(95, 99, 105, 110));
  NuscMap m = NuscMap::parse(w.json(), "mem");
  auto gt = m.extract_gt(kC, kC, 0.0, MapGtOptions{});
  ASSERT_EQ(gt.size(), 1u);
  const Polyline& p = gt[0].points;
  const Polyline want{{-5, -29.8}, {-5, -1}, {-5, 0}, {-5, 10},
                      {5, 10},     {5, 0},   {5, -1}, {5, -29.8}};
  ASSERT_EQ(p.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_NEAR(p[i].x, want[i].x, 1e-9) << i;
    EXPECT_NEAR(p[i].y, want[i].y, 1e-9) << i;
  }
}

TEST(MapNuscGt, PolygonWithManyVerticesKeepsEveryVertex) {
  MapWriter w;
  // A 24-gon of radius 2 around local (0, 10): one closed ring of 25.
  Polyline ngon;
  for (int k = 0; k < 24; ++k)
    ngon.push_back({100 + 2 * std::cos(k * M_PI / 12), 110 + 2 * std::sin(k * M_PI / 12)});
  w.polygon(NuscMap::kPedCrossing, ngon);
  NuscMap m = NuscMap::parse(w.json(), "mem");
  auto gt = m.extract_gt(kC, kC, 0.0, MapGtOptions{});
  ASSERT_EQ(gt.size(), 1u);
  EXPECT_EQ(gt[0].points.size(), 25u);
  EXPECT_EQ(gt[0].points.front(), gt[0].points.back());
  EXPECT_LT(signed_area(gt[0].points), 0.0);
}

TEST(MapNuscGt, EmptyPatchAndClassSelection) {
  MapWriter w;
  w.line(NuscMap::kLaneDivider, {{90, 100}, {120, 100}});
  w.polygon(NuscMap::kPedCrossing, rect(95, 95, 105, 100));
  NuscMap m = NuscMap::parse(w.json(), "mem");
  EXPECT_TRUE(m.extract_gt(1000.0, 1000.0, 0.0, MapGtOptions{}).empty());
  MapGtOptions only_ped;
  only_ped.classes = {"ped_crossing"};
  auto gt = m.extract_gt(kC, kC, 0.0, only_ped);
  ASSERT_EQ(gt.size(), 1u);
  EXPECT_EQ(gt[0].label, 0);
}

TEST(MapNuscGt, InvalidPolygonIsSkipped) {
  MapWriter w;
  // A bow-tie (self-intersecting) crossing is not valid → skipped.
  w.polygon(NuscMap::kPedCrossing, {{95, 95}, {105, 105}, {105, 95}, {95, 105}});
  NuscMap m = NuscMap::parse(w.json(), "mem");
  EXPECT_TRUE(m.extract_gt(kC, kC, 0.0, MapGtOptions{}).empty());
}

TEST(MapNuscGt, BadMapsAreRefusedWithTheirName) {
  MapWriter w;
  w.version = "1.2";
  DTCL_EXPECT_THROW_WITH(NuscMap::parse(w.json(), "m.json"),
                         "m.json: map expansion version 1.2 is not supported "
                         "(expected >= 1.3)");
  DTCL_EXPECT_THROW_WITH(NuscMap::parse("{\"version\":\"1.3\",\"node\":[],\"line\":[],"
                                        "\"polygon\":[]}",
                                        "m.json"),
                         "m.json: map expansion has no layer 'road_divider'");
  DTCL_EXPECT_THROW_CONTAINS(NuscMap::parse("{\"version\":", "m.json"), "m.json: malformed JSON");
  DTCL_EXPECT_THROW_WITH(NuscMap::load("/nonexistent/x.json"),
                         "/nonexistent/x.json: map expansion file not found");
  MapWriter d;
  d.line(NuscMap::kLaneDivider, {{0, 0}, {1, 1}});
  std::string j = d.json();
  j.replace(j.find("\"n1\"]"), 5, "\"zz\"]");
  DTCL_EXPECT_THROW_WITH(NuscMap::parse(j, "m.json"), "m.json: unknown node token zz in line l0");
}

}  // namespace
}  // namespace dtcl::data::map
