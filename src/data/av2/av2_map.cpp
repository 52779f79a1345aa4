#include "data/av2/av2_map.h"

#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace dtcl::data::av2 {

namespace {

// ordered_json keeps the file's key order (MapTRv2 depends on the lane order).
using json = nlohmann::ordered_json;

const json& field(const json& obj, const char* key, const std::string& where,
                  const std::string& elem) {
  auto it = obj.find(key);
  DTCL_CHECK(it != obj.end(), ErrorKind::kData, where, elem, ": missing '", key, "'");
  return *it;
}

Polyline3 points(const json& arr, const std::string& where, const std::string& elem) {
  DTCL_CHECK(arr.is_array(), ErrorKind::kData, where, elem, ": expected a point list");
  Polyline3 out;
  for (const json& p : arr) {
    DTCL_CHECK(p.is_object() && p.contains("x") && p.contains("y") && p["x"].is_number() &&
                   p["y"].is_number(),
               ErrorKind::kData, where, elem, ": expected points {\"x\", \"y\", \"z\"}");
    double z = p.contains("z") && p["z"].is_number() ? p["z"].get<double>() : 0.0;
    out.emplace_back(p["x"].get<double>(), p["y"].get<double>(), z);
  }
  return out;
}

std::vector<int64_t> ids(const json& obj, const char* key) {
  std::vector<int64_t> out;
  auto it = obj.find(key);
  if (it == obj.end() || !it->is_array()) return out;
  for (const json& v : *it) {
    if (v.is_number_integer()) out.push_back(v.get<int64_t>());
  }
  return out;
}

std::optional<int64_t> optional_id(const json& obj, const char* key) {
  auto it = obj.find(key);
  if (it == obj.end() || !it->is_number_integer()) return std::nullopt;
  return it->get<int64_t>();
}

std::string text(const json& obj, const char* key) {
  auto it = obj.find(key);
  return it != obj.end() && it->is_string() ? it->get<std::string>() : std::string();
}

int64_t element_id(const std::string& key, const json& v, const std::string& where,
                   const std::string& kind) {
  if (v.contains("id") && v["id"].is_number_integer()) return v["id"].get<int64_t>();
  try {
    return std::stoll(key);
  } catch (const std::exception&) {
    DTCL_FAIL(ErrorKind::kData, where, kind, " '", key, "': no integer id");
  }
}

// Point at arc length `d` along a 3-D polyline (clamped to its ends).
Eigen::Vector3d at_distance(const Polyline3& l, double d) {
  for (size_t i = 0; i + 1 < l.size(); ++i) {
    double seg = (l[i + 1] - l[i]).norm();
    if (d <= seg || i + 2 == l.size()) {
      double t = seg > 0 ? std::min(1.0, std::max(0.0, d / seg)) : 0.0;
      return l[i] + t * (l[i + 1] - l[i]);
    }
    d -= seg;
  }
  return l.empty() ? Eigen::Vector3d::Zero() : l.back();
}

Polyline3 resample3(const Polyline3& l, int n) {
  double len = 0;
  for (size_t i = 0; i + 1 < l.size(); ++i) len += (l[i + 1] - l[i]).norm();
  Polyline3 out;
  for (int k = 0; k < n; ++k) out.push_back(at_distance(l, n > 1 ? len * k / (n - 1) : 0.0));
  return out;
}

}  // namespace

Polyline3 LaneSegment::polygon() const {
  Polyline3 p = right_boundary;
  p.insert(p.end(), left_boundary.rbegin(), left_boundary.rend());
  if (!right_boundary.empty()) p.push_back(right_boundary.front());
  return p;
}

Polyline3 LaneSegment::centerline(int num_points) const {
  Polyline3 l = resample3(left_boundary, num_points), r = resample3(right_boundary, num_points);
  Polyline3 c(static_cast<size_t>(num_points));
  for (size_t i = 0; i < c.size(); ++i) c[i] = 0.5 * (l[i] + r[i]);
  return c;
}

Polyline3 PedestrianCrossing::polygon() const {
  if (edge1.size() < 2 || edge2.size() < 2) return {};
  return {edge1[0], edge1[1], edge2[1], edge2[0], edge1[0]};
}

const LaneSegment* Av2Map::lane(int64_t id) const {
  auto it = lanes.find(id);
  return it == lanes.end() ? nullptr : &it->second;
}

std::vector<const LaneSegment*> Av2Map::lanes_in_file_order() const {
  std::vector<const LaneSegment*> out;
  std::set<int64_t> listed;
  for (int64_t id : lane_order) {
    const LaneSegment* l = lane(id);
    if (l != nullptr && listed.insert(id).second) out.push_back(l);
  }
  for (const auto& [id, l] : lanes) {
    if (listed.count(id) == 0) out.push_back(&l);
  }
  return out;
}

Av2Map parse_av2_map(const std::string& contents, const std::string& where) {
  json root = json::parse(contents, nullptr, /*allow_exceptions=*/false);
  DTCL_CHECK(!root.is_discarded() && root.is_object(), ErrorKind::kData, where,
             "not a JSON object (expected an Argoverse 2 map)");
  Av2Map m;
  m.path = where;
  DTCL_CHECK(root.contains("lane_segments") && root["lane_segments"].is_object(), ErrorKind::kData,
             where, "missing 'lane_segments'");
  for (const auto& [key, v] : root["lane_segments"].items()) {
    const std::string elem = "lane segment " + key;
    LaneSegment l;
    l.id = element_id(key, v, where, "lane segment");
    l.is_intersection = v.value("is_intersection", false);
    l.lane_type = text(v, "lane_type");
    l.left_boundary = points(field(v, "left_lane_boundary", where, elem), where, elem);
    l.right_boundary = points(field(v, "right_lane_boundary", where, elem), where, elem);
    l.left_mark_type = text(v, "left_lane_mark_type");
    l.right_mark_type = text(v, "right_lane_mark_type");
    l.predecessors = ids(v, "predecessors");
    l.successors = ids(v, "successors");
    l.left_neighbor = optional_id(v, "left_neighbor_id");
    l.right_neighbor = optional_id(v, "right_neighbor_id");
    if (m.lanes.find(l.id) == m.lanes.end()) m.lane_order.push_back(l.id);
    m.lanes[l.id] = std::move(l);
  }
  if (root.contains("pedestrian_crossings") && root["pedestrian_crossings"].is_object()) {
    for (const auto& [key, v] : root["pedestrian_crossings"].items()) {
      const std::string elem = "pedestrian crossing " + key;
      PedestrianCrossing c;
      c.id = element_id(key, v, where, "pedestrian crossing");
      c.edge1 = points(field(v, "edge1", where, elem), where, elem);
      c.edge2 = points(field(v, "edge2", where, elem), where, elem);
      DTCL_CHECK(c.edge1.size() == 2 && c.edge2.size() == 2, ErrorKind::kData, where, elem,
                 ": edges need 2 points each, got ", c.edge1.size(), " and ", c.edge2.size());
      m.crossings[c.id] = std::move(c);
    }
  }
  if (root.contains("drivable_areas") && root["drivable_areas"].is_object()) {
    for (const auto& [key, v] : root["drivable_areas"].items()) {
      const std::string elem = "drivable area " + key;
      DrivableArea a;
      a.id = element_id(key, v, where, "drivable area");
      a.boundary = points(field(v, "area_boundary", where, elem), where, elem);
      if (!a.boundary.empty()) a.boundary.push_back(a.boundary.front());
      m.areas[a.id] = std::move(a);
    }
  }
  return m;
}

Av2Map read_av2_map(const std::string& path) { return parse_av2_map(io::read_file(path), path); }

}  // namespace dtcl::data::av2
