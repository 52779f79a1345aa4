// The Argoverse 2 vector map of one log (`log_map_archive_*.json`,
// shared/spec/data.md §4.3): lane segments, pedestrian crossings and
// drivable areas in the city frame, with 3-D points. Ids referenced by
// neighbour / predecessor / successor links may be absent from the local
// map: look them up with lane(), which returns nullptr for those.
//
//   Av2Map m = read_av2_map(log.map_path());
//   for (const auto& [id, lane] : m.lanes) { ... lane.left_boundary ... }
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace dtcl::data::av2 {

using Polyline3 = std::vector<Eigen::Vector3d>;  ///< city frame, metres

struct LaneSegment {
  int64_t id = 0;
  bool is_intersection = false;
  std::string lane_type;  ///< VEHICLE, BIKE, BUS
  Polyline3 left_boundary, right_boundary;
  std::string left_mark_type, right_mark_type;  ///< e.g. SOLID_WHITE, NONE
  std::vector<int64_t> predecessors, successors;
  std::optional<int64_t> left_neighbor, right_neighbor;

  /// av2 lane polygon: right boundary + reversed left boundary, closed.
  Polyline3 polygon() const;
  /// av2 centreline: the mean of both boundaries, each resampled to
  /// `num_points` points by arc length (3-D).
  Polyline3 centerline(int num_points = 10) const;
};

struct PedestrianCrossing {
  int64_t id = 0;
  Polyline3 edge1, edge2;  ///< 2 points each
  /// e1[0], e1[1], e2[1], e2[0], e1[0].
  Polyline3 polygon() const;
};

struct DrivableArea {
  int64_t id = 0;
  Polyline3 boundary;  ///< closed (the first point is appended)
};

struct Av2Map {
  std::string path;
  std::map<int64_t, LaneSegment> lanes;
  /// Lane ids in the order of the file's `lane_segments` object (a repeated
  /// id keeps its first place, as in av2's dict). MapTRv2 walks lanes in
  /// this order, which decides the order of its paths.
  std::vector<int64_t> lane_order;
  std::map<int64_t, PedestrianCrossing> crossings;
  std::map<int64_t, DrivableArea> areas;

  /// The lane segment `id`, or nullptr when the local map lacks it.
  const LaneSegment* lane(int64_t id) const;
  /// Every lane once: those of `lane_order` in that order, then any lane
  /// added to `lanes` without an entry there, by id.
  std::vector<const LaneSegment*> lanes_in_file_order() const;
};

/// Parses a map JSON file. A missing `pedestrian_crossings` key gives no
/// crossings (av2 does the same); malformed content throws dtcl::Error(kData)
/// naming the file and the element.
Av2Map read_av2_map(const std::string& path);
/// Parses map JSON text; `where` names it in errors.
Av2Map parse_av2_map(const std::string& text, const std::string& where);

}  // namespace dtcl::data::av2
