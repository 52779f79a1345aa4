// nuScenes map expansion (version >= 1.3, `maps/expansion/<location>.json`)
// and MapTR-exact vector ground truth (data.md §2–3). Plain C++ (simdjson +
// GEOS).
//
//   auto map = NuscMap::load(root + "/maps/expansion/boston-seaport.json");
//   MapGtOptions opt;  // 60 × 30 m patch, classes divider/ped_crossing/boundary
//   std::vector<MapInstance> gt = map.extract_gt(lidar2global, opt);
//   // gt: dividers, then crossings, then boundaries; raw clipped vertices in
//   // the 2-D lidar frame (x right, y forward), labels = index in opt.classes
//
// Only the layers MapTR uses are kept: road_divider, lane_divider,
// ped_crossing, road_segment, lane (plus node / line / polygon). A uniform
// grid over the records' bounding boxes makes a sample's extraction touch
// only the records near the patch. `extract_gt` is const and thread-safe
// (each thread uses its own GEOS context).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "core/geometry/pose.h"
#include "data/map/geos_context.h"

namespace dtcl::data::map {

struct MapGtOptions {
  double patch_h = 60.0;  ///< along the lidar y axis (forward), metres
  double patch_w = 30.0;  ///< along the lidar x axis (right), metres
  /// Class names in label order; known: divider, ped_crossing, boundary.
  /// Unknown names get no instances.
  std::vector<std::string> classes{"divider", "ped_crossing", "boundary"};
};

class NuscMap {
 public:
  /// Parses a map-expansion JSON. Throws dtcl::Error(kData, path, ...) for a
  /// missing file, a version below 1.3, a missing layer or a dangling
  /// node / line / polygon token.
  static NuscMap load(const std::string& path);
  /// Parses map-expansion JSON text (`where` names it in errors).
  static NuscMap parse(const std::string& json, const std::string& where);

  /// The MapTR instances of the patch around `lidar2global` (the key
  /// frame's LIDAR_TOP pose in the map frame): patch centre = its x/y, angle
  /// = its yaw (quaternion_yaw) in degrees.
  std::vector<MapInstance> extract_gt(const Pose3& lidar2global, const MapGtOptions& opt) const;
  /// Same, from the patch centre and angle (degrees) directly.
  std::vector<MapInstance> extract_gt(double cx, double cy, double angle_deg,
                                      const MapGtOptions& opt) const;

  const std::string& version() const { return version_; }
  const std::string& where() const { return where_; }
  std::array<double, 2> canvas_edge() const { return canvas_edge_; }
  size_t num_records(int layer) const { return layers_[layer].size(); }

  enum Layer { kRoadDivider = 0, kLaneDivider, kPedCrossing, kRoadSegment, kLane, kNumLayers };

  struct Record {
    std::string token;
    bool is_line = false;
    bool valid = true;                       ///< polygon records: shapely is_valid at load
    Polyline line;                           ///< line records (global frame)
    PolygonRings polygon;                    ///< polygon records (global frame)
    std::array<double, 4> bbox{0, 0, 0, 0};  ///< xmin, ymin, xmax, ymax
  };

 private:
  /// Records of `layer` whose bbox meets [xmin, xmax] × [ymin, ymax], in
  /// file order.
  std::vector<const Record*> query(int layer, double xmin, double ymin, double xmax,
                                   double ymax) const;
  void build_index();

  std::string where_;
  std::string version_;
  std::array<double, 2> canvas_edge_{0, 0};
  std::array<std::vector<Record>, kNumLayers> layers_;
  // Grid index: cell (i, j) of size cell_ over [gx0, ...) lists record ids.
  double cell_ = 50.0;
  double gx0_ = 0, gy0_ = 0;
  int gnx_ = 0, gny_ = 0;
  std::array<std::vector<std::vector<uint32_t>>, kNumLayers> grid_;
};

/// Compares map-expansion version strings as the devkit does (string
/// order on "major.minor"); true when `version` >= "1.3".
bool map_version_supported(const std::string& version);

}  // namespace dtcl::data::map
