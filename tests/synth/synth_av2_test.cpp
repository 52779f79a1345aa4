// `dtcl synth --format av2`: the synthetic world written as Argoverse 2
// logs and read back, unmodified, by Av2Dataset: layout and splits, 7
// decodable ring-camera images per sample, poses from the generator's own
// trajectory, lidar in the ego frame, vector GT on the generator's road
// geometry (and complete), config.yaml, and collation into a Batch.
#include <gtest/gtest.h>

#include <ATen/ATen.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "core/config/schema.h"
#include "core/error.h"
#include "data/av2/av2_dataset.h"
#include "data/av2/av2_log.h"
#include "data/av2/av2_map.h"
#include "data/loader/collate.h"
#include "synth/av2_output.h"
#include "synth/camera_rig.h"
#include "synth/road_network.h"
#include "synth/scene_plan.h"
#include "synth/synth_dataset.h"
#include "synth_test_options.h"
#include "test_paths.h"

namespace dtcl::synth {
namespace {

using namespace dtcl::data;  // the readers the synthetic world is checked with

namespace fs = std::filesystem;

constexpr int kScenes = 2;  // scene 1 is the validation log
constexpr int kSweeps = 3;  // 10 Hz
constexpr uint64_t kSeed = 3;

const std::string& dataset_root() {
  static const std::string root = [] {
    SynthOptions o = test::synth_test_options("synth_av2", kScenes, kSweeps, kSeed);
    o.format = OutputFormat::kAv2;
    const SynthStats st = generate_dataset(o);
    EXPECT_EQ(st.images, kScenes * kSweeps * 7);
    EXPECT_EQ(st.sweeps, kScenes * kSweeps);
    EXPECT_EQ(st.train_scenes, 1);
    EXPECT_EQ(st.val_scenes, 1);
    return o.out;
  }();
  return root;
}

DataConfig av2_config() {
  return config::load_section<DataConfig>(dataset_root() + "/config.yaml", "data");
}

// Distance from p to the polyline `line` (open).
double distance_to(const Vec2& p, const std::vector<Vec2>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 d = line[i + 1] - line[i];
    const double t = std::clamp((p - line[i]).dot(d) / std::max(d.squaredNorm(), 1e-12), 0.0, 1.0);
    best = std::min(best, (line[i] + t * d - p).norm());
  }
  return best;
}

// World polylines in the ego frame of `ego2global`.
std::vector<std::vector<Vec2>> to_ego(const std::vector<std::vector<Vec2>>& lines,
                                      const Pose3& ego2global) {
  const Pose3 inv = ego2global.inverse();
  std::vector<std::vector<Vec2>> out;
  for (const auto& l : lines) {
    std::vector<Vec2> e;
    for (const Vec2& p : l) e.push_back((inv * Eigen::Vector3d(p.x(), p.y(), 0.0)).head<2>());
    out.push_back(e);
  }
  return out;
}

double distance_to_any(const Vec2& p, const std::vector<std::vector<Vec2>>& lines) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& l : lines) best = std::min(best, distance_to(p, l));
  return best;
}

// On the edge of the box [-hx, hx] × [-hy, hy] (within tol).
bool on_box_edge(const Point2& p, double hx, double hy, double tol) {
  return (std::fabs(std::fabs(p.x) - hx) < tol && std::fabs(p.y) <= hy + tol) ||
         (std::fabs(std::fabs(p.y) - hy) < tol && std::fabs(p.x) <= hx + tol);
}

TEST(SynthAv2, LayoutSplitsAndConfig) {
  const std::string root = dataset_root();
  const std::string train = av2::split_dir(root, "train"), val = av2::split_dir(root, "val");
  EXPECT_EQ(train, root + "/sensor/train");
  int logs = 0;
  for (const auto& e : fs::directory_iterator(train)) {
    ++logs;
    const std::string d = e.path().string(), id = e.path().filename().string();
    EXPECT_EQ(id.size(), 36u);
    for (const char* f :
         {"/city_SE3_egovehicle.feather", "/calibration/egovehicle_SE3_sensor.feather",
          "/calibration/intrinsics.feather"}) {
      EXPECT_TRUE(fs::exists(d + f)) << d + f;
    }
    EXPECT_TRUE(fs::exists(d + "/map/log_map_archive_" + id + "____SYN_city_0.json"));
    EXPECT_EQ(av2::list_timestamps(d + "/sensors/lidar", ".feather").size(), size_t{kSweeps});
    for (const std::string& cam : av2::ring_cameras()) {
      EXPECT_EQ(av2::list_timestamps(d + "/sensors/cameras/" + cam, ".jpg").size(), size_t{kSweeps})
          << cam;
    }
  }
  EXPECT_EQ(logs, 1);
  EXPECT_EQ(std::distance(fs::directory_iterator(val), fs::directory_iterator()), 1);

  const DataConfig cfg = av2_config();
  EXPECT_EQ(cfg.dataset, DatasetKind::kArgoverse2);
  EXPECT_EQ(cfg.root, root);
  EXPECT_EQ(cfg.pc_range, (std::vector<double>{-30, -15, 30, 15}));
  EXPECT_EQ(cfg.av2.image_pad_size, 384);
  EXPECT_EQ(cfg.num_points, 10);  // inherited from dtcl_tiny_synth.yaml
}

TEST(SynthAv2, SamplesHaveSevenDecodableCamerasAndTheGeneratorsPoses) {
  const DataConfig cfg = av2_config();
  av2::Av2Dataset train(cfg, cfg.train_split), val(cfg, cfg.val_split);
  EXPECT_EQ(train.num_dropped(), 0);
  ASSERT_EQ(train.size(), size_t{kSweeps});  // every sweep (train_interval 1)
  EXPECT_EQ(val.size(), 1u);                 // sweep 0 only (val_interval 4)

  const World world = build_world(kSeed, world_nodes_for(kScenes));
  const ScenePlan sc = plan_scene(world, kSeed, 0, 2);  // 0.2 s need 2 key frames
  const Rig rig = make_av2_rig(SizePreset::kTiny);
  for (size_t i = 0; i < train.size(); ++i) {
    const Sample s = train.sample(i);
    EXPECT_EQ(s.current.location, "SYN");
    const Pose3 want = sc.ego.pose(world, 0.1 * static_cast<double>(i));
    EXPECT_LT((s.current.ego2global.translation - want.translation).norm(), 1e-9);
    EXPECT_LT(s.current.ego2global.rotation.angularDistance(want.rotation), 1e-9);
    ASSERT_EQ(s.current.cameras.size(), 7u);
    for (size_t c = 0; c < 7; ++c) {
      const CameraInfo& cam = s.current.cameras[c];
      EXPECT_EQ(cam.name, av2::ring_cameras()[c]);
      EXPECT_EQ(cam.name, rig.cameras[c].channel);
      const cv::Mat img = cv::imread(cam.image_path, cv::IMREAD_COLOR);
      ASSERT_FALSE(img.empty()) << cam.image_path;
      const bool portrait = c == 0;
      EXPECT_EQ(img.cols, portrait ? 291 : 384);
      EXPECT_EQ(img.rows, portrait ? 384 : 291);
      EXPECT_TRUE(cam.intrinsics.isApprox(rig.cameras[c].K, 1e-12));
      // Camera c fired 2·c ms after the sweep: its own ego pose is there.
      const Pose3 at_cam = sc.ego.pose(world, 0.1 * static_cast<double>(i) + 0.002 * c);
      EXPECT_LT((cam.ego2global.translation - at_cam.translation).norm(), 1e-9) << cam.name;
    }
  }
}

TEST(SynthAv2, LidarSweepIsInTheEgoFrame) {
  const DataConfig cfg = av2_config();
  av2::Av2Dataset train(cfg, cfg.train_split);
  const Sample s = train.sample(1);
  ASSERT_FALSE(s.current.lidar_path.empty());
  const av2::LidarSweep sw = av2::read_sweep(s.current.lidar_path);
  const size_t n = sw.xyz.size() / 3;
  ASSERT_GT(n, 1000u);
  ASSERT_EQ(sw.intensity.size(), n);
  // Most returns hit the ground plane, which is z = 0 in the AV2 ego frame
  // (the lidar sits 1.95 m above it).
  size_t ground = 0;
  for (size_t i = 0; i < n; ++i) ground += std::fabs(sw.xyz[3 * i + 2]) < 0.01f;
  EXPECT_GT(ground, n / 2);
}

TEST(SynthAv2, VectorGtLiesOnTheGeneratorsRoadsAndCoversItsDividers) {
  const DataConfig cfg = av2_config();
  const World world = build_world(kSeed, world_nodes_for(kScenes));
  std::vector<std::vector<Vec2>> dividers, crossings;
  for (const MapLine& d : world.dividers) dividers.push_back(d.line);
  for (const Crossing& c : world.crossings) {
    std::vector<Vec2> ring = c.ring;
    ring.push_back(c.ring.front());
    crossings.push_back(ring);
  }
  // MapTRv2 dividers are lane boundaries the map names a neighbour across
  // (painted or not): collect those.
  std::vector<std::vector<Vec2>> linked;
  const av2::Av2Map map = av2::parse_av2_map(av2_map_json(world), "synth");
  for (const auto& [id, lane] : map.lanes) {
    for (const auto* b : {lane.left_neighbor ? &lane.left_boundary : nullptr,
                          lane.right_neighbor ? &lane.right_boundary : nullptr}) {
      if (b == nullptr) continue;
      std::vector<Vec2> l;
      for (const Eigen::Vector3d& p : *b) l.emplace_back(p.x(), p.y());
      linked.push_back(l);
    }
  }
  for (const char* rules : {"maptrv2", "maptr"}) {
    SCOPED_TRACE(rules);
    const bool v2 = std::string(rules) == "maptrv2";
    DataConfig rcfg = cfg;
    rcfg.av2.gt_rules = rules;
    int count[3] = {0, 0, 0};
    for (const std::string& split : {cfg.train_split, cfg.val_split}) {
      av2::Av2Dataset ds(rcfg, split);
      for (size_t i = 0; i < ds.size(); ++i) {
        const Sample s = ds.sample(i);
        const Pose3& pose = s.current.ego2global;
        const auto div_ego = to_ego(dividers, pose), cross_ego = to_ego(crossings, pose);
        const auto linked_ego = to_ego(linked, pose);
        const auto curb_ego = to_ego(world.curbs, pose);
        std::vector<std::vector<Vec2>> gt_div;
        for (const MapInstance& g : s.gt) {
          ASSERT_GE(g.label, 0);
          ASSERT_LT(g.label, 3);
          ++count[g.label];
          std::vector<Vec2> pts;
          for (const Point2& p : g.points) {
            const Vec2 q(p.x, p.y);
            pts.push_back(q);
            if (g.label == 0) {
              // MapTRv2 simplifies dividers (0.2 m) before clipping, so a cut
              // point can sit on a chord of a bend; lanes are >= 3.2 m apart.
              EXPECT_LT(distance_to_any(q, v2 ? linked_ego : div_ego), 0.21) << q.transpose();
            } else if (g.label == 1) {
              // The patch border is enlarged (MapTR) or shrunk (MapTRv2) by 0.2 m.
              EXPECT_TRUE(distance_to_any(q, cross_ego) < 0.01 ||
                          on_box_edge(p, 30.2, 15.2, 0.01) || on_box_edge(p, 29.8, 14.8, 0.01))
                  << q.transpose();
            } else {
              EXPECT_TRUE(distance_to_any(q, curb_ego) < 0.01 || on_box_edge(p, 29.8, 14.8, 0.01))
                  << q.transpose();
            }
          }
          if (g.label == 0) gt_div.push_back(pts);
        }
        // MapTR main: every painted divider vertex inside the range is
        // covered by the GT. (MapTRv2 drops the centre line of a road with
        // no median — both reversed copies form a loop — and takes
        // unpainted neighbour boundaries: Av2DividersV2.* test its rules.)
        if (v2) continue;
        for (const auto& l : div_ego) {
          for (const Vec2& p : l) {
            if (std::fabs(p.x()) < 29.5 && std::fabs(p.y()) < 14.5) {
              EXPECT_LT(distance_to_any(p, gt_div), 0.21) << p.transpose();
            }
          }
        }
      }
    }
    EXPECT_GT(count[0], 0);
    EXPECT_GT(count[1], 0);
    EXPECT_GT(count[2], 0);
  }
}

TEST(SynthAv2, MapMarksOnlyThePaintedLaneBoundaries) {
  const World world = build_world(kSeed, world_nodes_for(kScenes));
  const av2::Av2Map m = av2::parse_av2_map(av2_map_json(world), "synth");
  EXPECT_EQ(m.crossings.size(), world.crossings.size());
  EXPECT_EQ(m.areas.size(), world.road_segments.size());
  size_t marked = 0;
  for (const auto& [id, lane] : m.lanes) {
    EXPECT_EQ(lane.right_boundary.size(), lane.left_boundary.size());
    for (const auto* side : {&lane.left_mark_type, &lane.right_mark_type}) {
      if (*side == "NONE") continue;
      ++marked;
      const av2::Polyline3& b =
          side == &lane.left_mark_type ? lane.left_boundary : lane.right_boundary;
      // A marked boundary is a painted divider of the world, vertex for vertex.
      for (const Eigen::Vector3d& p : b) {
        double best = 1e9;
        for (const MapLine& d : world.dividers)
          best = std::min(best, distance_to(p.head<2>(), d.line));
        EXPECT_LT(best, 1e-9);
      }
    }
    for (int64_t next : lane.successors) {
      const av2::LaneSegment* n = m.lane(next);
      ASSERT_NE(n, nullptr);
      EXPECT_LT((n->left_boundary.front() - lane.left_boundary.back()).norm(), 1e-9);
    }
  }
  EXPECT_GT(marked, 0u);
}

TEST(SynthAv2, NeighboursFollowTheRealAv2Convention) {
  // The convention of the real PIT map (docs/data_av2.md): a right
  // neighbour's left boundary is this lane's right boundary; a left
  // neighbour is either the next lane in (its right boundary is this lane's
  // left) or the oncoming lane, naming this one back as its left neighbour,
  // with exactly the reversed left boundary; lanes that share a boundary
  // line are neighbours, painted or not.
  const World world = build_world(kSeed, world_nodes_for(kScenes));
  const av2::Av2Map m = av2::parse_av2_map(av2_map_json(world), "synth");
  auto reversed = [](av2::Polyline3 l) {
    std::reverse(l.begin(), l.end());
    return l;
  };
  int same = 0, opposite = 0, unpainted = 0;
  for (const auto& [id, lane] : m.lanes) {
    if (lane.right_neighbor) {
      const av2::LaneSegment* n = m.lane(*lane.right_neighbor);
      ASSERT_NE(n, nullptr);
      EXPECT_EQ(n->left_boundary, lane.right_boundary);
      EXPECT_EQ(n->left_neighbor, id);
      ++same;
      unpainted += lane.right_mark_type == "NONE";
    }
    if (lane.left_neighbor) {
      const av2::LaneSegment* n = m.lane(*lane.left_neighbor);
      ASSERT_NE(n, nullptr);
      if (n->right_neighbor == id) {
        EXPECT_EQ(n->right_boundary, lane.left_boundary);
      } else {
        EXPECT_EQ(n->left_neighbor, id);
        EXPECT_EQ(n->left_boundary, reversed(lane.left_boundary));
        ++opposite;
      }
    }
    // Any other lane sharing a boundary line (either way round) is linked.
    for (const auto& [oid, other] : m.lanes) {
      if (oid == id) continue;
      const bool shares = other.left_boundary == lane.left_boundary ||
                          other.left_boundary == reversed(lane.left_boundary) ||
                          other.right_boundary == lane.left_boundary;
      if (shares) {
        EXPECT_EQ(lane.left_neighbor, oid) << id;
      }
    }
  }
  EXPECT_GT(same, 0);
  EXPECT_GT(opposite, 0);
  EXPECT_GT(unpainted, 0);  // neighbours beside crossings, where nothing is painted
}

TEST(SynthAv2, CollatesIntoABatch) {
  DataConfig cfg = av2_config();
  cfg.num_workers = 0;
  cfg.photometric_aug = false;
  av2::Av2Dataset ds(cfg, cfg.train_split);
  std::vector<Sample> samples = {ds.sample(0), ds.sample(2)};
  Batch b = collate(samples, {0, 2}, cfg, /*training=*/false, 0);
  ASSERT_EQ(b.batch_size(), 2);
  // 384-pixel square canvas × image_scale 0.5 = 192 (a multiple of 32).
  EXPECT_EQ(b.current.images.sizes(), (std::vector<int64_t>{2, 7, 3, 192, 192}));
  ASSERT_EQ(b.current.targets.labels.size(), 2u);
  EXPECT_GT(b.current.targets.labels[0].size(0), 0);
}

TEST(SynthAv2, ASingleLogIsInBothSplits) {
  SynthOptions o;
  o.out = test::make_temp_dir("synth_av2_one");
  o.scenes = 1;
  o.frames = 2;
  o.threads = 2;
  o.format = OutputFormat::kAv2;
  const SynthStats st = generate_dataset(o);
  EXPECT_EQ(st.train_scenes, 1);
  EXPECT_EQ(st.val_scenes, 1);
  EXPECT_FALSE(fs::exists(o.out + "/config.yaml"));  // no base config given
  DataConfig cfg;
  cfg.dataset = DatasetKind::kArgoverse2;
  cfg.root = o.out;
  cfg.pc_range = {-30, -15, 30, 15};
  cfg.cameras = av2::ring_cameras();
  av2::Av2Dataset train(cfg, "train"), val(cfg, "val");
  EXPECT_EQ(train.size(), 2u);
  EXPECT_EQ(val.size(), 1u);
  EXPECT_EQ(train.sample(0).current.token, val.sample(0).current.token);
  fs::remove_all(o.out);
}

TEST(SynthAv2, BadFormatAndPreviewAreUsageErrors) {
  DTCL_EXPECT_THROW_WITH(parse_format("kitti"), "--format: expected nuscenes | av2, got 'kitti'");
  SynthOptions o;
  o.out = test::make_temp_dir("synth_av2_bad");
  o.format = OutputFormat::kAv2;
  o.preview = true;
  DTCL_EXPECT_THROW_WITH(generate_dataset(o),
                         "--preview: is only available with --format nuscenes");
}

}  // namespace
}  // namespace dtcl::synth
