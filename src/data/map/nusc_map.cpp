#include "data/map/nusc_map.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "core/error.h"
#include "data/map/json_fields.h"

namespace dtcl::data::map {
namespace {

struct RawLine {
  std::string token;
  std::vector<std::string> nodes;
};
struct RawPolygon {
  std::string token;
  std::vector<std::string> exterior;
  std::vector<std::vector<std::string>> holes;
};
struct RawRef {
  std::string token, ref;  // ref = line_token or polygon_token
};

const char* layer_name(int l) {
  static const char* names[] = {"road_divider", "lane_divider", "ped_crossing", "road_segment",
                                "lane"};
  return names[l];
}

std::array<double, 4> bbox_of(const Polyline& p) {
  std::array<double, 4> b{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                          std::numeric_limits<double>::lowest(),
                          std::numeric_limits<double>::lowest()};
  for (const Point2& q : p) {
    b[0] = std::min(b[0], q.x);
    b[1] = std::min(b[1], q.y);
    b[2] = std::max(b[2], q.x);
    b[3] = std::max(b[3], q.y);
  }
  return b;
}

using Record = NuscMap::Record;
using Layers = std::array<std::vector<Record>, NuscMap::kNumLayers>;

// The tables of a map expansion file as read, before node tokens resolve.
struct RawMap {
  std::string version;
  std::array<double, 2> canvas_edge{0, 0};
  std::unordered_map<std::string, Point2> nodes;
  std::vector<RawLine> lines;
  std::vector<RawPolygon> polys;
  std::array<std::vector<RawRef>, NuscMap::kNumLayers> refs;
  std::array<bool, NuscMap::kNumLayers> seen{};
  bool has_version = false, has_node = false, has_line = false, has_polygon = false;
};

bool is_line_layer(int l) { return l == NuscMap::kRoadDivider || l == NuscMap::kLaneDivider; }

void read_nodes(json::value& v, const std::string& where, std::string_view key, RawMap& raw) {
  for (auto el : json::take(v.get_array(), where, key)) {
    std::string tok;
    Point2 p;
    for (auto f : json::take(el.get_object(), where, key)) {
      std::string_view k = json::take(f.unescaped_key(), where, key);
      if (k == "token")
        tok = json::str(json::take(f.value(), where, k), where, k);
      else if (k == "x")
        p.x = json::number(json::take(f.value(), where, k), where, k);
      else if (k == "y")
        p.y = json::number(json::take(f.value(), where, k), where, k);
    }
    raw.nodes[tok] = p;
  }
}

void read_lines(json::value& v, const std::string& where, std::string_view key, RawMap& raw) {
  for (auto el : json::take(v.get_array(), where, key)) {
    RawLine l;
    for (auto f : json::take(el.get_object(), where, key)) {
      std::string_view k = json::take(f.unescaped_key(), where, key);
      if (k == "token")
        l.token = json::str(json::take(f.value(), where, k), where, k);
      else if (k == "node_tokens")
        l.nodes = json::strings(json::take(f.value(), where, k), where, k);
    }
    raw.lines.push_back(std::move(l));
  }
}

void read_polygons(json::value& v, const std::string& where, std::string_view key, RawMap& raw) {
  for (auto el : json::take(v.get_array(), where, key)) {
    RawPolygon p;
    for (auto f : json::take(el.get_object(), where, key)) {
      std::string_view k = json::take(f.unescaped_key(), where, key);
      if (k == "token") {
        p.token = json::str(json::take(f.value(), where, k), where, k);
      } else if (k == "exterior_node_tokens") {
        p.exterior = json::strings(json::take(f.value(), where, k), where, k);
      } else if (k == "holes") {
        for (auto h : json::take(json::take(f.value(), where, k).get_array(), where, k)) {
          std::vector<std::string> hole;
          for (auto hf : json::take(h.get_object(), where, k)) {
            std::string_view hk = json::take(hf.unescaped_key(), where, k);
            if (hk == "node_tokens")
              hole = json::strings(json::take(hf.value(), where, hk), where, hk);
          }
          p.holes.push_back(std::move(hole));
        }
      }
    }
    raw.polys.push_back(std::move(p));
  }
}

// The records of layer l (token and line_token / polygon_token).
void read_refs(json::value& v, const std::string& where, std::string_view key, int l, RawMap& raw) {
  raw.seen[static_cast<size_t>(l)] = true;
  const char* ref_key = is_line_layer(l) ? "line_token" : "polygon_token";
  for (auto el : json::take(v.get_array(), where, key)) {
    RawRef r;
    for (auto f : json::take(el.get_object(), where, key)) {
      std::string_view k = json::take(f.unescaped_key(), where, key);
      if (k == "token")
        r.token = json::str(json::take(f.value(), where, k), where, k);
      else if (k == ref_key)
        r.ref = json::str(json::take(f.value(), where, k), where, k);
    }
    raw.refs[static_cast<size_t>(l)].push_back(std::move(r));
  }
}

RawMap read_raw(const std::string& text, const std::string& where) {
  RawMap raw;
  simdjson::padded_string padded(text);
  simdjson::ondemand::parser parser;
  simdjson::ondemand::document doc = json::take(parser.iterate(padded), where, "document");
  simdjson::ondemand::object root = json::take(doc.get_object(), where, "top level");
  for (auto field : root) {
    std::string_view key = json::take(field.unescaped_key(), where, "key");
    json::value v = json::take(field.value(), where, key);
    if (key == "version") {
      raw.version = json::str(v, where, key);
      raw.has_version = true;
    } else if (key == "canvas_edge") {
      std::vector<double> e;
      json::numbers(v, e, where, key);
      if (e.size() == 2) raw.canvas_edge = {e[0], e[1]};
    } else if (key == "node") {
      raw.has_node = true;
      read_nodes(v, where, key, raw);
    } else if (key == "line") {
      raw.has_line = true;
      read_lines(v, where, key, raw);
    } else if (key == "polygon") {
      raw.has_polygon = true;
      read_polygons(v, where, key, raw);
    } else {
      for (int l = 0; l < NuscMap::kNumLayers; ++l) {
        if (key == layer_name(l)) read_refs(v, where, key, l, raw);
      }
    }
  }
  return raw;
}

void check_raw(const RawMap& raw, const std::string& where) {
  DTCL_CHECK(raw.has_version, ErrorKind::kData, where, "map expansion has no 'version'");
  DTCL_CHECK(map_version_supported(raw.version), ErrorKind::kData, where, "map expansion version ",
             raw.version, " is not supported (expected >= 1.3)");
  DTCL_CHECK(raw.has_node, ErrorKind::kData, where, "map expansion has no layer 'node'");
  DTCL_CHECK(raw.has_line, ErrorKind::kData, where, "map expansion has no layer 'line'");
  DTCL_CHECK(raw.has_polygon, ErrorKind::kData, where, "map expansion has no layer 'polygon'");
  for (int l = 0; l < NuscMap::kNumLayers; ++l)
    DTCL_CHECK(raw.seen[static_cast<size_t>(l)], ErrorKind::kData, where,
               "map expansion has no layer '", layer_name(l), "'");
}

// The layers' records with their node tokens resolved to points (lines and
// polygons without nodes dropped, as MapTR does).
Layers resolve_records(const RawMap& raw, const std::string& where) {
  auto node_list = [&](const std::vector<std::string>& toks, const std::string& owner) {
    Polyline out;
    out.reserve(toks.size());
    for (const std::string& t : toks) {
      auto it = raw.nodes.find(t);
      DTCL_CHECK(it != raw.nodes.end(), ErrorKind::kData, where, "unknown node token ", t, " in ",
                 owner);
      out.push_back(it->second);
    }
    return out;
  };
  std::unordered_map<std::string, size_t> line_index, poly_index;
  for (size_t i = 0; i < raw.lines.size(); ++i) line_index[raw.lines[i].token] = i;
  for (size_t i = 0; i < raw.polys.size(); ++i) poly_index[raw.polys[i].token] = i;

  Layers layers;
  GeosContext& g = GeosContext::local();
  for (int l = 0; l < NuscMap::kNumLayers; ++l) {
    for (const RawRef& r : raw.refs[static_cast<size_t>(l)]) {
      Record rec;
      rec.token = r.token;
      rec.is_line = is_line_layer(l);
      if (rec.is_line) {
        auto it = line_index.find(r.ref);
        DTCL_CHECK(it != line_index.end(), ErrorKind::kData, where, "unknown line token ", r.ref,
                   " in ", layer_name(l), " ", r.token);
        rec.line = node_list(raw.lines[it->second].nodes, "line " + r.ref);
        if (rec.line.empty()) continue;  // MapTR skips lines without nodes
        rec.bbox = bbox_of(rec.line);
      } else {
        // lane_connector-like records without a polygon carry nothing.
        if (r.ref.empty()) continue;
        auto it = poly_index.find(r.ref);
        DTCL_CHECK(it != poly_index.end(), ErrorKind::kData, where, "unknown polygon token ", r.ref,
                   " in ", layer_name(l), " ", r.token);
        const RawPolygon& rp = raw.polys[it->second];
        rec.polygon.exterior = node_list(rp.exterior, "polygon " + rp.token);
        for (const auto& h : rp.holes)
          if (!h.empty()) rec.polygon.holes.push_back(node_list(h, "polygon " + rp.token));
        Geom geom = g.polygon(rec.polygon);
        rec.valid = g.is_valid(geom);
        if (rec.polygon.exterior.empty()) continue;
        rec.bbox = bbox_of(rec.polygon.exterior);
      }
      layers[static_cast<size_t>(l)].push_back(std::move(rec));
    }
  }
  return layers;
}

}  // namespace

bool map_version_supported(const std::string& version) { return version >= std::string("1.3"); }

NuscMap NuscMap::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  DTCL_CHECK(in.good(), ErrorKind::kData, path, "map expansion file not found");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

NuscMap NuscMap::parse(const std::string& text, const std::string& where) {
  RawMap raw = read_raw(text, where);
  check_raw(raw, where);
  NuscMap m;
  m.where_ = where;
  m.version_ = std::move(raw.version);
  m.canvas_edge_ = raw.canvas_edge;
  m.layers_ = resolve_records(raw, where);
  m.build_index();
  return m;
}

void NuscMap::build_index() {
  double x0 = std::numeric_limits<double>::max(), y0 = x0;
  double x1 = std::numeric_limits<double>::lowest(), y1 = x1;
  for (const auto& layer : layers_)
    for (const Record& r : layer) {
      x0 = std::min(x0, r.bbox[0]);
      y0 = std::min(y0, r.bbox[1]);
      x1 = std::max(x1, r.bbox[2]);
      y1 = std::max(y1, r.bbox[3]);
    }
  if (x0 > x1) {
    gnx_ = gny_ = 0;
    return;
  }
  // 50 m cells, or coarser so that neither side has more than kMaxCells:
  // the grid only narrows the records a patch tests, and a file whose
  // nodes span 1e41 m must not ask for 1e39 cells.
  constexpr double kMaxCells = 256;  // 12.8 km at 50 m; nuScenes maps are 2-4 km
  const double extent = std::max(x1 - x0, y1 - y0);
  DTCL_CHECK(std::isfinite(extent), ErrorKind::kData, where_,
             "node coordinates span more than the range of a double");
  cell_ = std::max(50.0, extent / kMaxCells);
  gx0_ = x0;
  gy0_ = y0;
  gnx_ = std::min(static_cast<int>((x1 - x0) / cell_), static_cast<int>(kMaxCells)) + 1;
  gny_ = std::min(static_cast<int>((y1 - y0) / cell_), static_cast<int>(kMaxCells)) + 1;
  for (int l = 0; l < kNumLayers; ++l) {
    auto& grid = grid_[static_cast<size_t>(l)];
    grid.assign(static_cast<size_t>(gnx_) * static_cast<size_t>(gny_), {});
    const auto& recs = layers_[static_cast<size_t>(l)];
    for (uint32_t id = 0; id < recs.size(); ++id) {
      const auto& b = recs[id].bbox;
      const int i0 = static_cast<int>((b[0] - gx0_) / cell_),
                i1 = static_cast<int>((b[2] - gx0_) / cell_);
      const int j0 = static_cast<int>((b[1] - gy0_) / cell_),
                j1 = static_cast<int>((b[3] - gy0_) / cell_);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) grid[static_cast<size_t>(j * gnx_ + i)].push_back(id);
    }
  }
}

std::vector<const NuscMap::Record*> NuscMap::query(int layer, double xmin, double ymin, double xmax,
                                                   double ymax) const {
  std::vector<const Record*> out;
  if (gnx_ == 0) return out;
  // Clamped before the conversion: a patch far outside the map (or NaN) is
  // not representable as a cell index.
  auto cell = [&](double v, double o, int n) {
    const double c = std::floor((v - o) / cell_);
    if (!(c > 0)) return 0;
    return c >= n - 1 ? n - 1 : static_cast<int>(c);
  };
  const int i0 = cell(xmin, gx0_, gnx_), i1 = cell(xmax, gx0_, gnx_);
  const int j0 = cell(ymin, gy0_, gny_), j1 = cell(ymax, gy0_, gny_);
  std::vector<uint32_t> ids;
  const auto& grid = grid_[static_cast<size_t>(layer)];
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      const auto& c = grid[static_cast<size_t>(j * gnx_ + i)];
      ids.insert(ids.end(), c.begin(), c.end());
    }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  const auto& recs = layers_[static_cast<size_t>(layer)];
  for (uint32_t id : ids) {
    const auto& b = recs[id].bbox;
    if (b[0] <= xmax && b[2] >= xmin && b[1] <= ymax && b[3] >= ymin) out.push_back(&recs[id]);
  }
  return out;
}

std::vector<MapInstance> NuscMap::extract_gt(const Pose3& lidar2global,
                                             const MapGtOptions& opt) const {
  // MapTR's quaternion_yaw: the rotated x axis' heading.
  const Eigen::Vector3d v = lidar2global.rotation.toRotationMatrix() * Eigen::Vector3d::UnitX();
  const double yaw = std::atan2(v.y(), v.x());
  return extract_gt(lidar2global.translation.x(), lidar2global.translation.y(), yaw / M_PI * 180.0,
                    opt);
}

std::vector<MapInstance> NuscMap::extract_gt(double cx, double cy, double angle_deg,
                                             const MapGtOptions& opt) const {
  auto label_of = [&](const char* name) {
    for (size_t i = 0; i < opt.classes.size(); ++i)
      if (opt.classes[i] == name) return static_cast<int>(i);
    return -1;
  };
  const int divider = label_of("divider"), ped = label_of("ped_crossing"),
            boundary = label_of("boundary");
  GeosContext& g = GeosContext::local();
  Geom patch = g.rotated_box(cx, cy, opt.patch_h, opt.patch_w, angle_deg);
  const std::array<double, 4> pb = g.bounds(patch);
  const double mx = opt.patch_w / 2.0, my = opt.patch_h / 2.0;
  std::vector<MapInstance> out;

  if (divider >= 0) {
    for (int l : {kRoadDivider, kLaneDivider}) {
      for (const Record* r : query(l, pb[0], pb[1], pb[2], pb[3])) {
        Geom line = g.line_string(r->line);
        if (!line) continue;
        Geom cut = g.intersection(line, patch);
        if (g.is_empty(cut)) continue;
        for (Polyline& p : g.lines_of(g.to_local(cut, cx, cy, angle_deg)))
          if (p.size() >= 2) out.push_back({divider, std::move(p)});
      }
    }
  }
  auto clipped_polygons = [&](int layer) {
    std::vector<Geom> parts;
    for (const Record* r : query(layer, pb[0], pb[1], pb[2], pb[3])) {
      if (!r->valid) continue;
      Geom poly = g.polygon(r->polygon);
      Geom cut = g.intersection(poly, patch);
      if (g.is_empty(cut)) continue;
      if (g.polygons_of(cut).empty()) continue;
      parts.push_back(g.to_local(cut, cx, cy, angle_deg));
    }
    return parts;
  };
  if (ped >= 0) {
    Geom u = g.unary_union(clipped_polygons(kPedCrossing));
    if (!g.is_empty(u))
      for (Polyline& p : polygon_contours(g, u, -mx - 0.2, -my - 0.2, mx + 0.2, my + 0.2))
        out.push_back({ped, std::move(p)});
  }
  if (boundary >= 0) {
    Geom roads = g.unary_union(clipped_polygons(kRoadSegment));
    Geom lanes = g.unary_union(clipped_polygons(kLane));
    std::vector<Geom> both;
    if (roads) both.push_back(std::move(roads));
    if (lanes) both.push_back(std::move(lanes));
    Geom u = g.unary_union(std::move(both));
    if (!g.is_empty(u))
      for (Polyline& p : polygon_contours(g, u, -mx + 0.2, -my + 0.2, mx - 0.2, my - 0.2))
        out.push_back({boundary, std::move(p)});
  }
  return out;
}

}  // namespace dtcl::data::map
