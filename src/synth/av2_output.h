// `dtcl synth --format av2`: the synthetic world written as Argoverse 2
// sensor logs (shared/spec/data.md §4.1–4.3) that av2::Av2Dataset reads
// unmodified. Same World, trajectories and renderer as the nuScenes output;
// the rig is make_av2_rig() (7 ring cameras, roof lidar).
//
// Layout under options.out (one log per scene, its id a UUID-style hash of
// the seed and the scene index):
//   sensor/{train,val}/<log>/city_SE3_egovehicle.feather   (every sensor time)
//   sensor/{train,val}/<log>/calibration/egovehicle_SE3_sensor.feather, intrinsics.feather
//   sensor/{train,val}/<log>/sensors/lidar/<ts>.feather    (10 Hz, ego frame)
//   sensor/{train,val}/<log>/sensors/cameras/<ring_cam>/<ts>.jpg  (camera c at +2·c ms)
//   sensor/{train,val}/<log>/map/log_map_archive_<log>____SYN_city_0.json
//   config.yaml (_base_ = options.base_config, data.dataset = av2)
// The split is val_scene_indices(); a single scene's log is in train/ and
// linked from val/. `options.frames` is the number of lidar sweeps per log.
//
//   SynthOptions o;  o.out = "/tmp/av2";  o.format = OutputFormat::kAv2;
//   generate_dataset(o);   // dispatches here
#pragma once

#include <cstdint>
#include <string>

#include "synth/road_network.h"
#include "synth/synth_options.h"

namespace dtcl::synth {

/// City code written into the map file name.
constexpr const char* kAv2City = "SYN";
/// Lidar sweep period of the AV2 output (10 Hz), nanoseconds.
constexpr int64_t kAv2SweepPeriodNs = 100'000'000;

/// The AV2 map JSON of `world` (city frame = the world frame, z = 0):
///  - lane_segments: every lane of every road piece, split along the road
///    where its painted dividers start and end; a boundary that carries a
///    divider paints DOUBLE_SOLID_YELLOW (centre line), SOLID_YELLOW
///    (median edge) or DASHED_WHITE (between lanes), other boundaries
///    (kerbs, the unpainted ends at crossings) NONE; successors and
///    predecessors chain the pieces of one lane; on the painted pieces,
///    left_neighbor_id / right_neighbor_id name the lane across each
///    painted boundary (the oncoming lane across the centre), so MapTRv2's
///    neighbour-based divider rule finds the same dividers;
///  - pedestrian_crossings: edge1 / edge2 are the two kerb-to-kerb sides;
///  - drivable_areas: one per road piece and intersection box.
/// Ids are unique positive integers (lanes, then crossings, then areas).
std::string av2_map_json(const World& world);

/// Writes the AV2 logs for validated options (called by generate_dataset).
SynthStats generate_av2_logs(const SynthOptions& options);

}  // namespace dtcl::synth
