#include "synth/map_writer.h"

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>

#include "synth/synth_random.h"

namespace dtcl::synth {
namespace {

using nlohmann::json;

class MapBuilder {
 public:
  explicit MapBuilder(uint64_t seed) : seed_(seed) {
    for (const char* k : {"node", "line", "polygon", "drivable_area", "road_segment", "road_block",
                          "lane", "ped_crossing", "walkway", "stop_line", "carpark_area",
                          "road_divider", "lane_divider", "traffic_light", "lane_connector"}) {
      j_[k] = json::array();
    }
    j_["arcline_path_3"] = json::object();
    j_["connectivity"] = json::object();
  }

  std::string token(int layer, size_t index) {
    return token_uuid(
        mix(seed_, 0x3a9, static_cast<uint64_t>(layer), static_cast<uint64_t>(index)));
  }

  std::string node(const Vec2& p) {
    const Vec2 q = round_mm(p);
    const std::pair<int64_t, int64_t> key(std::llround(q.x() * 1000.0),
                                          std::llround(q.y() * 1000.0));
    auto it = nodes_.find(key);
    if (it != nodes_.end()) return it->second;
    const std::string t = token(0, nodes_.size());
    j_["node"].push_back({{"token", t}, {"x", q.x()}, {"y", q.y()}});
    nodes_.emplace(key, t);
    return t;
  }

  std::vector<std::string> node_list(const std::vector<Vec2>& pts) {
    std::vector<std::string> out;
    for (const auto& p : pts) {
      std::string t = node(p);
      if (out.empty() || out.back() != t) out.push_back(std::move(t));
    }
    return out;
  }

  std::string line(const std::vector<Vec2>& pts) {
    const std::string t = token(1, j_["line"].size());
    j_["line"].push_back({{"token", t}, {"node_tokens", node_list(pts)}});
    return t;
  }

  std::string polygon(const Ring& ring) {
    std::vector<std::string> nodes = node_list(ring);
    if (nodes.size() > 1 && nodes.front() == nodes.back()) nodes.pop_back();
    const std::string t = token(2, j_["polygon"].size());
    j_["polygon"].push_back(
        {{"token", t}, {"exterior_node_tokens", nodes}, {"holes", json::array()}});
    return t;
  }

  json& operator[](const char* k) { return j_[k]; }
  json& root() { return j_; }

 private:
  uint64_t seed_;
  json j_;
  std::map<std::pair<int64_t, int64_t>, std::string> nodes_;
};

}  // namespace

std::string map_expansion_json(const World& world, uint64_t seed) {
  MapBuilder b(seed);
  b.root()["version"] = "1.3";
  b.root()["canvas_edge"] = {std::ceil(world.xmax + 50.0), std::ceil(world.ymax + 50.0)};

  const std::string drivable = b.token(3, 0);
  std::vector<std::string> seg_tokens, seg_polys;
  for (size_t i = 0; i < world.road_segments.size(); ++i) {
    const auto& s = world.road_segments[i];
    const std::string poly = b.polygon(s.ring);
    seg_polys.push_back(poly);
    seg_tokens.push_back(b.token(4, i));
    b["road_segment"].push_back({{"token", seg_tokens.back()},
                                 {"polygon_token", poly},
                                 {"is_intersection", s.is_intersection},
                                 {"drivable_area_token", drivable}});
  }
  b["drivable_area"].push_back({{"token", drivable}, {"polygon_tokens", seg_polys}});

  for (size_t i = 0; i < world.lanes.size(); ++i) {
    const auto& l = world.lanes[i];
    const std::string poly = b.polygon(l.ring);
    // The ring is [lower edge forward, upper edge backward]; its two short
    // sides are the lane's edge lines.
    const size_t half = l.ring.size() / 2;
    const std::string from = b.line({l.ring.front(), l.ring.back()});
    const std::string to = b.line({l.ring[half - 1], l.ring[half]});
    b["lane"].push_back({{"token", b.token(5, i)},
                         {"polygon_token", poly},
                         {"lane_type", "CAR"},
                         {"from_edge_line_token", from},
                         {"to_edge_line_token", to},
                         {"left_lane_divider_segments", json::array()},
                         {"right_lane_divider_segments", json::array()}});
  }

  for (size_t i = 0; i < world.crossings.size(); ++i) {
    const auto& c = world.crossings[i];
    b["ped_crossing"].push_back({{"token", b.token(6, i)},
                                 {"polygon_token", b.polygon(c.ring)},
                                 {"road_segment_token", seg_tokens.at(c.road_segment)}});
  }
  for (size_t i = 0; i < world.walkways.size(); ++i) {
    b["walkway"].push_back(
        {{"token", b.token(7, i)}, {"polygon_token", b.polygon(world.walkways[i].ring)}});
  }
  for (size_t i = 0; i < world.stop_lines.size(); ++i) {
    b["stop_line"].push_back({{"token", b.token(8, i)},
                              {"polygon_token", b.polygon(world.stop_lines[i].ring)},
                              {"stop_line_type", "PED_CROSSING"},
                              {"ped_crossing_tokens", json::array()},
                              {"traffic_light_tokens", json::array()},
                              {"road_block_token", ""}});
  }
  size_t road_div = 0, lane_div = 0;
  for (const auto& d : world.dividers) {
    const std::string line = b.line(d.line);
    const std::string seg = d.road_segment >= 0 ? seg_tokens.at(d.road_segment) : std::string();
    if (d.road_divider) {
      b["road_divider"].push_back(
          {{"token", b.token(9, road_div++)}, {"line_token", line}, {"road_segment_token", seg}});
    } else {
      json segs = json::array();
      const auto nodes = b.node_list(d.line);
      for (size_t k = 0; k < nodes.size(); ++k) {
        segs.push_back({{"node_token", nodes[k]},
                        {"segment_type", k + 1 < nodes.size() ? "SINGLE_DASHED_WHITE" : "NIL"}});
      }
      b["lane_divider"].push_back({{"token", b.token(10, lane_div++)},
                                   {"line_token", line},
                                   {"lane_divider_segments", segs}});
    }
  }
  return b.root().dump();
}

}  // namespace dtcl::synth
