#include "synth/av2_output.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "core/parallel_for.h"
#include "core/stopwatch.h"
#include "data/av2/av2_log.h"
#include "synth/av2_log_writer.h"
#include "synth/camera_rig.h"
#include "synth/ground_paint.h"
#include "synth/renderer.h"
#include "synth/scene_plan.h"
#include "synth/synth_random.h"
#include "synth/towns.h"

namespace dtcl::synth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json points_json(const std::vector<Vec2>& line) {
  json a = json::array();
  for (const Vec2& p : line) a.push_back({{"x", p.x()}, {"y", p.y()}, {"z", 0.0}});
  return a;
}

// The painted divider span [ua, ub] of the road piece, if it has dividers.
const MapLine* piece_dividers(const World& world, int line, const RoadPiece& p) {
  for (const MapLine& d : world.dividers) {
    if (d.grid_line == line && d.ua >= p.u0 - 1e-9 && d.ub <= p.u1 + 1e-9) return &d;
  }
  return nullptr;
}

std::string log_id(uint64_t seed, int scene) {
  return token_uuid(mix(seed, 0xa52, static_cast<uint64_t>(scene)));
}

// Spans along a piece; only the middle one (between the crossings and stop
// lines) carries paint.
struct Span {
  double ua, ub;
  bool painted;
};

std::vector<Span> piece_spans(const World& world, int li, const RoadPiece& p) {
  if (const MapLine* d = piece_dividers(world, li, p)) {
    return {{p.u0, d->ua, false}, {d->ua, d->ub, true}, {d->ub, p.u1, false}};
  }
  return {{p.u0, p.u1, false}};
}

// The lane segments of piece `p` of line `li`, ids from `first_id`: ids are
// fixed first ([side][lane][span]) so that lanes can name their neighbours.
// Returns the number of ids used.
int64_t add_piece_lanes(json& lanes, const World& world, int li, const RoadPiece& p,
                        int64_t first_id) {
  const GridLine& g = world.lines[static_cast<size_t>(li)];
  const double m = 0.5 * g.median, lw = g.lane_width;
  const std::vector<Span> spans = piece_spans(world, li, p);
  const int n_spans = static_cast<int>(spans.size());
  auto lane_id = [&](int side, int k, int span) {
    return first_id + ((side > 0 ? 1 : 0) * g.lanes + k) * n_spans + span;
  };
  for (int side : {-1, 1}) {
    // Right-hand traffic: the lanes right of +u (side -1) travel +u;
    // either way the inner edge is the lane's left boundary.
    for (int k = 0; k < g.lanes; ++k) {
      const double inner = side * (m + k * lw), outer = side * (m + (k + 1) * lw);
      const char* inner_mark = k > 0             ? "DASHED_WHITE"
                               : g.median == 0.0 ? "DOUBLE_SOLID_YELLOW"
                                                 : "SOLID_YELLOW";
      const char* outer_mark = k + 1 < g.lanes ? "DASHED_WHITE" : "NONE";
      int64_t prev = 0;
      for (int step = 0; step < n_spans; ++step) {
        const int si = side > 0 ? n_spans - 1 - step : step;  // travel order
        const Span& s = spans[static_cast<size_t>(si)];
        if (s.ub - s.ua < 1e-6) continue;
        std::vector<Vec2> left = sample_line(g, s.ua, s.ub, inner);
        std::vector<Vec2> right = sample_line(g, s.ua, s.ub, outer);
        if (side > 0) {
          std::reverse(left.begin(), left.end());
          std::reverse(right.begin(), right.end());
        }
        const int64_t id = lane_id(side, k, si);
        json pred = json::array();
        if (prev != 0) {
          pred.push_back(prev);
          lanes[std::to_string(prev)]["successors"].push_back(id);
        }
        // Neighbours as in real AV2 maps (docs/data_av2.md): every lane
        // that shares a boundary, painted or not: the next lane in or out
        // (same direction) and, when the road has no median, the
        // oncoming inner lane, whose left boundary is this one's
        // reversed. Lanes either side of a median share nothing.
        json left_nb = nullptr, right_nb = nullptr;
        if (k > 0) {
          left_nb = lane_id(side, k - 1, si);
        } else if (g.median == 0.0) {
          left_nb = lane_id(-side, 0, si);
        }
        if (k + 1 < g.lanes) right_nb = lane_id(side, k + 1, si);
        lanes[std::to_string(id)] = {{"id", id},
                                     {"is_intersection", false},
                                     {"lane_type", "VEHICLE"},
                                     {"left_lane_boundary", points_json(left)},
                                     {"right_lane_boundary", points_json(right)},
                                     {"left_lane_mark_type", s.painted ? inner_mark : "NONE"},
                                     {"right_lane_mark_type", s.painted ? outer_mark : "NONE"},
                                     {"left_neighbor_id", left_nb},
                                     {"right_neighbor_id", right_nb},
                                     {"predecessors", pred},
                                     {"successors", json::array()}};
        prev = id;
      }
    }
  }
  return 2 * g.lanes * n_spans;
}

}  // namespace

std::string av2_map_json(const World& world) {
  json lanes = json::object(), crossings = json::object(), areas = json::object();
  int64_t next_id = 1;
  for (size_t li = 0; li < world.lines.size(); ++li) {
    for (const RoadPiece& p : world.lines[li].pieces) {
      next_id += add_piece_lanes(lanes, world, static_cast<int>(li), p, next_id);
    }
  }
  for (const Crossing& c : world.crossings) {
    const int64_t id = next_id++;
    crossings[std::to_string(id)] = {{"id", id},
                                     {"edge1", points_json({c.ring[0], c.ring[1]})},
                                     {"edge2", points_json({c.ring[3], c.ring[2]})}};
  }
  for (const MapPolygon& seg : world.road_segments) {
    const int64_t id = next_id++;
    areas[std::to_string(id)] = {{"id", id}, {"area_boundary", points_json(seg.ring)}};
  }
  json root = {
      {"lane_segments", lanes}, {"pedestrian_crossings", crossings}, {"drivable_areas", areas}};
  return root.dump();
}

namespace {

data::av2::Calibration rig_calibration(const Rig& rig) {
  data::av2::Calibration calib;
  for (const RigCamera& cam : rig.cameras) {
    calib.sensor2ego[cam.channel] = cam.cam2ego;
    dtcl::data::av2::CameraIntrinsics k;
    k.K = cam.K;
    k.width = cam.width;
    k.height = cam.height;
    calib.intrinsics[cam.channel] = k;
  }
  calib.sensor2ego[rig.lidar_name] = rig.lidar2ego;
  return calib;
}

// Capture times of one log: job j = f · (cams + 1) + c, c == cams is the
// sweep.
struct LogCaptures {
  int per_frame = 0;
  std::vector<int64_t> stamp;      ///< [job] ns
  std::vector<double> when;        ///< [job] scene seconds
  std::map<int64_t, Pose3> poses;  ///< ego2city by stamp
  std::vector<Pose3> positions;    ///< ego2city of every job
};

LogCaptures plan_log_captures(const World& world, const Rig& rig, const ScenePlan& sc, int frames) {
  const int num_cams = static_cast<int>(rig.cameras.size());
  LogCaptures out;
  out.per_frame = num_cams + 1;
  const int64_t t0_ns = sc.t0_us * 1000;
  out.stamp.resize(static_cast<size_t>(frames * out.per_frame));
  out.when.resize(out.stamp.size());
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < out.per_frame; ++c) {
      const double offset = c < num_cams ? rig.cameras[c].time_offset_s : 0.0;
      const size_t j = static_cast<size_t>(f * out.per_frame + c);
      out.stamp[j] = t0_ns + f * kAv2SweepPeriodNs + std::llround(offset * 1e9);
      out.when[j] = 1e-9 * static_cast<double>(f * kAv2SweepPeriodNs) + offset;
      const Pose3 p = sc.ego.pose(world, out.when[j]);
      out.poses[out.stamp[j]] = p;
      out.positions.push_back(p);
    }
  }
  return out;
}

void write_log_poses(Av2LogWriter& writer, const LogCaptures& lc) {
  std::vector<int64_t> ts;
  std::vector<Pose3> ego2city;
  for (const auto& [t, p] : lc.poses) {
    ts.push_back(t);
    ego2city.push_back(p);
  }
  writer.write_poses(ts, ego2city);
}

// LiDAR returns in the lidar frame (x, y, z, intensity, ring) → an AV2
// sweep in the ego frame.
data::av2::LidarSweep sweep_in_ego(const std::vector<float>& pts, const Pose3& lidar2ego) {
  data::av2::LidarSweep sweep;
  const size_t n = pts.size() / 5;
  sweep.xyz.reserve(3 * n);
  sweep.intensity.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d e =
        lidar2ego * Eigen::Vector3d(pts[5 * i], pts[5 * i + 1], pts[5 * i + 2]);
    for (int a = 0; a < 3; ++a) sweep.xyz.push_back(static_cast<float>(e[a]));
    sweep.intensity.push_back(
        static_cast<uint8_t>(std::clamp(std::lround(pts[5 * i + 3]), 0L, 255L)));
  }
  return sweep;
}

// Renders and writes every image and sweep of one log on `threads` threads.
void render_log(Av2LogWriter& writer, const World& world, const GroundPaint& paint, const Rig& rig,
                const ScenePlan& sc, const LogCaptures& lc, const SynthOptions& o, int threads) {
  const int num_cams = static_cast<int>(rig.cameras.size());
  parallel_for(static_cast<size_t>(o.frames * lc.per_frame), threads, [&](size_t job_index) {
    const int job = static_cast<int>(job_index);
    const int f = job / lc.per_frame, c = job % lc.per_frame;
    const std::vector<Box> boxes = boxes_at(world, sc, lc.when[job]);
    const Pose3& ego = lc.poses.at(lc.stamp[job]);
    if (c < num_cams) {
      const RigCamera& cam = rig.cameras[c];
      cv::Mat img = render_camera(paint, sc, cam, ego * cam.cam2ego, boxes, f, c);
      if (!img.isContinuous()) img = img.clone();
      writer.write_image(cam.channel, lc.stamp[job],
                         std::vector<uint8_t>(img.data, img.data + img.total() * 3), img.cols,
                         img.rows);
    } else {
      const std::vector<float> pts = sample_lidar(
          paint, ego * rig.lidar2ego, boxes, lidar_azimuth_steps(o.size), mix(sc.seed, 0xa2da, f));
      writer.write_sweep(lc.stamp[job], sweep_in_ego(pts, rig.lidar2ego));
    }
  });
}

void write_av2_config(const std::string& root, const SynthOptions& o, const Rig& rig) {
  if (o.base_config.empty()) return;
  const int pad = std::max(rig.cameras[0].width, rig.cameras[0].height);
  std::string yaml = config_yaml_head(o, root);
  yaml += "  dataset: av2\n";
  yaml += "  train_split: train\n";
  yaml += "  val_split: val\n";
  if (o.towns > 1) {
    // The same logs as the directories under split_scheme original.
    yaml += "  splits_file: " + root + "/splits.json\n";
    yaml +=
        "  # --set data.split_scheme=geographic: train and val from different towns "
        "(splits.json \"geographic\")\n";
  }
  yaml += "  pc_range: [-30.0, -15.0, 30.0, 15.0]\n";
  std::string cams;
  for (const RigCamera& cam : rig.cameras) cams += (cams.empty() ? "" : ", ") + cam.channel;
  yaml += "  cameras: [" + cams + "]\n";
  yaml += "  bev_h: 25\n";
  yaml += "  bev_w: 50\n";
  yaml += "  av2:\n";
  yaml += "    train_interval: 1\n";
  yaml += "    val_interval: 4\n";
  yaml += "    sync_tolerance_ms: 16.67\n";
  yaml += "    image_pad_size: " + std::to_string(pad) + "\n";
  yaml += "    exclude_failed_logs: true\n";
  // MCL's canvas must cover the AV2 range (60 x 30 m) at its 0.15 m cells.
  yaml += "loss:\n";
  yaml += "  mcl:\n";
  yaml += "    canvas: [200, 400]\n";
  io::write_file_atomic(root + "/config.yaml", yaml);
}

/// splits.json of a world of several towns: the logs of each split
/// directory by id, and the "geographic" object (whole towns in val, as
/// the nuScenes layout's); sets its sizes in `st`.
void write_av2_splits(const std::string& root, const SynthOptions& o,
                      const std::vector<std::string>& ids, const std::vector<int>& val,
                      SynthStats& st) {
  json train_ids = json::array(), val_ids = json::array();
  for (int s = 0; s < o.scenes; ++s) {
    const bool is_val = std::find(val.begin(), val.end(), s) != val.end();
    (is_val ? val_ids : train_ids).push_back(ids[static_cast<size_t>(s)]);
  }
  const json splits = {{"source", "dtcl synth --format av2 --seed " + std::to_string(o.seed)},
                       {"train", train_ids},
                       {"val", val_ids},
                       {"geographic", geographic_splits_json(o, ids, st)}};
  io::write_file_atomic(root + "/splits.json", splits.dump(1) + "\n");
}

}  // namespace

SynthStats generate_av2_logs(const SynthOptions& o) {
  const Stopwatch since_start;
  const std::string root = fs::absolute(o.out).lexically_normal().string();
  io::make_dirs(root);
  const int threads = render_threads(o);
  // One town is the world of every earlier version (build_town's seed is
  // the dataset's); with several, log s is driven in town s mod towns.
  std::vector<World> towns;
  std::vector<std::string> town_maps;
  for (int t = 0; t < o.towns; ++t) {
    towns.push_back(build_town(o.seed, t, o.towns, o.scenes));
    town_maps.push_back(av2_map_json(towns.back()));
  }
  const Rig rig = make_av2_rig(o.size);
  const int num_cams = static_cast<int>(rig.cameras.size());
  const std::vector<int> val = val_scene_indices(o.scenes);
  std::vector<std::string> ids;

  // Key frames (2 Hz) the scene planner needs to cover the sweeps (10 Hz).
  const double duration = (o.frames - 1) * 1e-9 * static_cast<double>(kAv2SweepPeriodNs);
  const int key_frames = std::max(2, static_cast<int>(std::ceil(duration / kKeyFramePeriod)) + 1);
  const data::av2::Calibration calib = rig_calibration(rig);

  SynthStats st;
  st.threads = threads;
  st.scenes = o.scenes;
  double render_s = 0;
  st.towns = o.towns;
  for (int s = 0; s < o.scenes; ++s) {
    const auto town = static_cast<size_t>(town_of_scene(s, o.towns));
    const World& world = towns[town];
    const ScenePlan sc = plan_scene(world, o.seed, s, key_frames);
    const bool is_val = std::find(val.begin(), val.end(), s) != val.end();
    const bool in_train = !is_val || o.scenes == 1;
    const std::string id = log_id(o.seed, s);
    ids.push_back(id);
    const std::string dir = root + "/sensor/" + (in_train ? "train/" : "val/") + id;
    Av2LogWriter writer(dir);
    writer.write_calibration(calib);
    writer.write_map(town_maps[town], kAv2City);
    for (const RigCamera& cam : rig.cameras) io::make_dirs(dir + "/sensors/cameras/" + cam.channel);

    const LogCaptures lc = plan_log_captures(world, rig, sc, o.frames);
    write_log_poses(writer, lc);
    const GroundPaint paint = paint_around(world, lc.positions);
    const Stopwatch render_time;
    render_log(writer, world, paint, rig, sc, lc, o, threads);
    render_s += render_time.seconds();
    if (o.scenes == 1) {
      // The one log is both splits: val/<id> links to train/<id>.
      io::make_dirs(root + "/sensor/val");
      std::error_code ec;
      fs::remove(root + "/sensor/val/" + id, ec);
      fs::create_directory_symlink("../train/" + id, root + "/sensor/val/" + id);
    }
    st.frames += o.frames;
    st.images += num_cams * o.frames;
    st.sweeps += o.frames;
    if (in_train) ++st.train_scenes;
    if (is_val) ++st.val_scenes;
    log::debug("synth av2: log ", id, " (", sc.name, ") done");
  }
  if (o.towns > 1) write_av2_splits(root, o, ids, val, st);
  write_av2_config(root, o, rig);
  st.render_seconds = render_s;
  st.images_per_second = render_s > 0 ? st.images / render_s : 0.0;
  st.seconds = since_start.seconds();
  return st;
}

}  // namespace dtcl::synth
