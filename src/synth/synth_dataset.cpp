#include "synth/synth_dataset.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "core/parallel_for.h"
#include "core/stopwatch.h"
#include "synth/av2_output.h"
#include "synth/ground_paint.h"
#include "synth/map_writer.h"
#include "synth/nusc_tables.h"
#include "synth/preview.h"
#include "synth/renderer.h"
#include "synth/road_network.h"
#include "synth/scene_plan.h"
#include "synth/synth_random.h"
#include "synth/towns.h"

namespace dtcl::synth {
namespace {

namespace fs = std::filesystem;
void write_binary(const std::string& path, const std::vector<float>& data) {
  std::ofstream f(path, std::ios::binary);
  DTCL_CHECK(f.good(), ErrorKind::kIo, path, "cannot open for writing");
  f.write(reinterpret_cast<const char*>(data.data()),
          static_cast<std::streamsize>(data.size() * sizeof(float)));
  DTCL_CHECK(f.good(), ErrorKind::kIo, path, "write failed");
}

void write_jpeg(const std::string& path, const cv::Mat& img) {
  DTCL_CHECK(cv::imwrite(path, img, {cv::IMWRITE_JPEG_QUALITY, 92}), ErrorKind::kIo, path,
             "cannot write JPEG");
}

std::string blob_name(const std::string& log, const char* channel, int64_t ts, const char* ext) {
  return std::string("samples/") + channel + "/" + log + "__" + channel + "__" +
         std::to_string(ts) + ext;
}

}  // namespace

namespace {

// maps/expansion/<location>.json and the semantic-prior raster of the whole
// map (map.json), 0.5 m per pixel, registered with `tables`.
void write_map_files(const std::string& root, const World& world, uint64_t seed,
                     NuscTables& tables) {
  io::make_dirs(root + "/maps/expansion");
  io::write_file_atomic(root + "/maps/expansion/" + world.location + ".json",
                        map_expansion_json(world, seed));
  const GroundPaint prior(world, 0.0, 0.0, world.xmax + 50.0, world.ymax + 50.0, 0.5);
  cv::Mat grey;
  prior.raster().convertTo(grey, CV_8U, 40.0);
  const std::string name = "maps/" + token32(mix(seed, 0x9a9)) + ".png";
  DTCL_CHECK(cv::imwrite(root + "/" + name, grey), ErrorKind::kIo, root + "/" + name,
             "cannot write PNG");
  tables.add_map(name, world.location);
}

// One scene's captures (six cameras and the LiDAR per key frame), the
// vehicle annotations of each key frame, and every capture's pose.
struct SceneCaptures {
  std::vector<std::array<Capture, kNumChannels>> caps;  ///< [frame][channel]
  std::vector<std::vector<Annotation>> anns;            ///< [frame]
  std::vector<double> cap_time;                         ///< [frame · channel] scene seconds
  std::vector<Pose3> positions;                         ///< ego2global of every capture
};

// The vehicles within 60 m of `ego` at key-frame time t_kf.
std::vector<Annotation> annotations_at(const World& world, const ScenePlan& sc, double t_kf,
                                       const Eigen::Vector3d& ego) {
  std::vector<Annotation> out;
  const std::vector<Box> boxes = boxes_at(world, sc, t_kf);
  for (size_t v = 0; v < boxes.size(); ++v) {
    const Box& b = boxes[v];
    if ((b.centre - Vec2(ego.x(), ego.y())).norm() > 60.0) continue;
    Annotation a;
    a.vehicle = static_cast<int>(v);
    a.centre = Eigen::Vector3d(b.centre.x(), b.centre.y(), 0.5 * b.height);
    a.yaw = b.yaw;
    a.width = b.width;
    a.length = b.length;
    a.height = b.height;
    a.truck = sc.vehicles[v].truck;
    a.moving = sc.vehicles[v].moving;
    out.push_back(a);
  }
  return out;
}

SceneCaptures plan_captures(const World& world, const Rig& rig, const ScenePlan& sc,
                            const std::string& log_name, int frames) {
  SceneCaptures out;
  out.caps.resize(frames);
  out.anns.resize(frames);
  out.cap_time.resize(static_cast<size_t>(frames) * kNumChannels);
  for (int f = 0; f < frames; ++f) {
    const double t_kf = f * kKeyFramePeriod;
    const int64_t ts_kf = sc.t0_us + static_cast<int64_t>(f) * 500000;
    for (int c = 0; c < kNumChannels; ++c) {
      const double t = c < 6 ? t_kf + rig.cameras[c].time_offset_s : t_kf;
      Capture& cap = out.caps[f][c];
      cap.timestamp = c < 6 ? ts_kf + std::llround(rig.cameras[c].time_offset_s * 1e6) : ts_kf;
      cap.ego2global = sc.ego.pose(world, t);
      cap.width = c < 6 ? rig.cameras[c].width : 0;
      cap.height = c < 6 ? rig.cameras[c].height : 0;
      cap.filename =
          blob_name(log_name, NuscTables::channel(c), cap.timestamp, c < 6 ? ".jpg" : ".pcd.bin");
      out.cap_time[static_cast<size_t>(f) * kNumChannels + c] = t;
      out.positions.push_back(cap.ego2global);
    }
    out.anns[f] = annotations_at(world, sc, t_kf, out.caps[f][6].ego2global.translation);
  }
  return out;
}

// Renders and writes every capture of a scene over `paint` on `threads`
// threads; camera images of `preview_frame` go to `preview` when non-null.
void render_scene(const std::string& root, const World& world, const GroundPaint& paint,
                  const Rig& rig, const ScenePlan& sc, const SceneCaptures& sc_caps,
                  const SynthOptions& o, int threads, int preview_frame,
                  std::vector<cv::Mat>* preview) {
  parallel_for(static_cast<size_t>(o.frames * kNumChannels), threads, [&](size_t job_index) {
    const int job = static_cast<int>(job_index);
    const int f = job / kNumChannels, c = job % kNumChannels;
    const Capture& cap = sc_caps.caps[f][c];
    const double t = sc_caps.cap_time[job];
    const std::vector<Box> boxes = boxes_at(world, sc, t);
    const std::string path = root + "/" + cap.filename;
    if (c < 6) {
      const Pose3 cam2global = cap.ego2global * rig.cameras[c].cam2ego;
      cv::Mat img = render_camera(paint, sc, rig.cameras[c], cam2global, boxes, f, c);
      write_jpeg(path, img);
      if (preview && f == preview_frame) (*preview)[c] = img;
    } else {
      const Pose3 lidar2global = cap.ego2global * rig.lidar2ego;
      write_binary(path, sample_lidar(paint, lidar2global, boxes, lidar_azimuth_steps(o.size),
                                      mix(sc.seed, 0x11da, f)));
    }
  });
}

std::string scene_name(int s) {
  char name[32];
  std::snprintf(name, sizeof(name), "scene-%04d", s + 1);
  return name;
}

// splits.json by scene name; sets the split sizes in `st`.
void write_splits(const std::string& root, const SynthOptions& o, SynthStats& st) {
  const std::vector<int> val = val_scene_indices(o.scenes);
  nlohmann::json train_names = nlohmann::json::array(), val_names = nlohmann::json::array();
  for (int s = 0; s < o.scenes; ++s) {
    const bool is_val = std::find(val.begin(), val.end(), s) != val.end();
    if (is_val) val_names.push_back(scene_name(s));
    if (!is_val || o.scenes == 1) train_names.push_back(scene_name(s));
  }
  nlohmann::json splits = {{"source", "dtcl synth --seed " + std::to_string(o.seed)},
                           {"train", train_names},
                           {"val", val_names},
                           {"mini_train", train_names},
                           {"mini_val", val_names}};
  if (o.towns > 1) {
    std::vector<std::string> names;
    for (int s = 0; s < o.scenes; ++s) names.push_back(scene_name(s));
    splits["geographic"] = geographic_splits_json(o, names, st);
  }
  io::write_file_atomic(root + "/splits.json", splits.dump(1) + "\n");
  st.train_scenes = static_cast<int>(train_names.size());
  st.val_scenes = static_cast<int>(val_names.size());
}

void write_config(const std::string& root, const SynthOptions& o) {
  if (o.base_config.empty()) return;
  std::string yaml = config_yaml_head(o, root);
  yaml += "  version: v1.0-mini\n";
  yaml += "  splits_file: " + root + "/splits.json\n";
  yaml += "  train_split: train\n";
  yaml += "  val_split: val\n";
  if (o.towns > 1) {
    yaml +=
        "  # --set data.split_scheme=geographic: train and val from different towns "
        "(splits.json \"geographic\")\n";
  }
  io::write_file_atomic(root + "/config.yaml", yaml);
}

}  // namespace

SynthStats generate_dataset(const SynthOptions& o) {
  DTCL_CHECK(!o.out.empty(), ErrorKind::kUsage, "--out", "an output directory is required");
  DTCL_CHECK(o.scenes >= 1, ErrorKind::kUsage, "--scenes", "must be >= 1, got ", o.scenes);
  DTCL_CHECK(o.frames >= 2, ErrorKind::kUsage, "--frames", "must be >= 2, got ", o.frames);
  DTCL_CHECK(o.towns >= 1 && o.towns <= o.scenes, ErrorKind::kUsage, "--towns",
             "must be in [1, --scenes = ", o.scenes, "] (every town has a scene), got ", o.towns);
  if (o.format == OutputFormat::kAv2) {
    DTCL_CHECK(!o.preview, ErrorKind::kUsage, "--preview",
               "is only available with --format nuscenes");
    return generate_av2_logs(o);
  }
  const Stopwatch since_start;
  const std::string root = fs::absolute(o.out).lexically_normal().string();
  io::make_dirs(root);
  const int threads = render_threads(o);

  std::vector<World> towns;
  const Rig rig = make_rig(o.size);
  NuscTables tables(o.seed, rig);
  for (int t = 0; t < o.towns; ++t) {
    towns.push_back(build_town(o.seed, t, o.towns, o.scenes));
    write_map_files(root, towns.back(), town_seed(o.seed, t, o.towns), tables);
  }
  for (int c = 0; c < kNumChannels; ++c) io::make_dirs(root + "/samples/" + NuscTables::channel(c));

  SynthStats st;
  st.threads = threads;
  st.scenes = o.scenes;
  st.towns = o.towns;
  double render_s = 0;
  std::vector<cv::Mat> preview_images(6);
  Pose3 preview_lidar;
  const int preview_frame = o.frames / 2;

  for (int s = 0; s < o.scenes; ++s) {
    const World& world = towns[static_cast<size_t>(town_of_scene(s, o.towns))];
    const ScenePlan sc = plan_scene(world, o.seed, s, o.frames);
    char log_name[64];
    std::snprintf(log_name, sizeof(log_name), "synth-s%llu-%s",
                  static_cast<unsigned long long>(o.seed), sc.name.c_str());
    const SceneCaptures caps = plan_captures(world, rig, sc, log_name, o.frames);
    const GroundPaint paint = paint_around(world, caps.positions);
    const Stopwatch render_time;
    render_scene(root, world, paint, rig, sc, caps, o, threads, preview_frame,
                 o.preview && s == 0 ? &preview_images : nullptr);
    render_s += render_time.seconds();
    if (o.preview && s == 0) preview_lidar = caps.caps[preview_frame][6].ego2global * rig.lidar2ego;
    tables.add_scene(sc, caps.caps, caps.anns, world.location);
    st.frames += o.frames;
    st.images += 6 * o.frames;
    st.sweeps += o.frames;
    log::debug("synth: ", sc.name, " done");
  }
  tables.write(root + "/v1.0-mini");
  write_splits(root, o, st);
  write_config(root, o);

  if (o.preview) {
    const cv::Mat sheet = contact_sheet(towns.front(), preview_images, preview_lidar);
    st.preview_path = root + "/preview.png";
    DTCL_CHECK(cv::imwrite(st.preview_path, sheet, {cv::IMWRITE_PNG_COMPRESSION, 9}),
               ErrorKind::kIo, st.preview_path, "cannot write PNG");
  }
  st.render_seconds = render_s;
  st.images_per_second = render_s > 0 ? st.images / render_s : 0.0;
  st.seconds = since_start.seconds();
  return st;
}

}  // namespace dtcl::synth
