#include "data/loader/collate.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/parallel_for.h"
#include "core/random.h"
#include "data/can_bus.h"
#include "data/lidar_sweep.h"
#include "data/map/aux_seg_targets.h"
#include "data/map/instance_targets.h"
#include "data/map/raster_targets.h"
#include "data/pipeline/image_pipeline.h"
#include "data/pipeline/lidar_depth.h"

namespace dtcl::data {
namespace {

void put4(float* dst, const Eigen::Matrix4d& m) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) dst[r * 4 + c] = static_cast<float>(m(r, c));
}

pipeline::ImageOptions image_options(const DataConfig& cfg, bool training) {
  pipeline::ImageOptions o;
  o.scale = cfg.image_scale;
  o.pad_divisor = cfg.pad_divisor;
  for (size_t i = 0; i < 3; ++i) {
    o.mean[i] = cfg.img_mean[i];
    o.std[i] = cfg.img_std[i];
  }
  o.photometric = training && cfg.photometric_aug;
  return o;
}

// The network's can_bus (data/can_bus.h): the frame's absolute vector
// (FrameInfo::can_bus, else built from ego2global with zero CAN signals),
// with [0:3] and [17] replaced by deltas to the previous frame of the queue
// (zero for the oldest), as MapTR's forward_test / union2one do.
void can_bus(const FrameInfo& f, const FrameInfo* prev, float* out) {
  const CanBusVector v = f.can_bus ? *f.can_bus : maptr_can_bus(f.ego2global, CanSignals{});
  std::fill(out, out + 18, 0.0f);
  for (size_t i = 3; i < 17; ++i) out[i] = static_cast<float>(v[i]);
  if (prev) {
    const Eigen::Vector3d d = f.ego2global.translation - prev->ego2global.translation;
    for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(d[i]);
    out[17] = static_cast<float>(
        (patch_angle_rad(f.ego2global) - patch_angle_rad(prev->ego2global)) * 180.0 / M_PI);
  }
}

void vector_targets(const std::vector<const std::vector<MapInstance>*>& gts,
                    const std::vector<uint64_t>& seeds, const DataConfig& cfg, MapTargets& t) {
  const int P = cfg.num_points, S = cfg.max_orderings;
  const Range2d box = Range2d::from_pc_range(cfg.pc_range);
  for (size_t b = 0; b < gts.size(); ++b) {
    const auto& gt = *gts[b];
    const int64_t G = static_cast<int64_t>(gt.size());
    at::Tensor labels = at::empty({G}, at::kLong);
    at::Tensor pts = at::empty({G, S, P, 2}, at::kFloat);
    int64_t* lp = labels.data_ptr<int64_t>();
    float* pp = pts.data_ptr<float>();
    std::mt19937_64 rng(seeds[b]);
    for (int64_t g = 0; g < G; ++g) {
      lp[g] = gt[static_cast<size_t>(g)].label;
      const auto perms =
          map::equivalent_orderings(gt[static_cast<size_t>(g)].points, P, S, box, rng);
      for (int s = 0; s < S; ++s)
        for (int p = 0; p < P; ++p) {
          const size_t o = ((static_cast<size_t>(g) * S + s) * P + p) * 2;
          pp[o] = static_cast<float>(perms[static_cast<size_t>(s)][static_cast<size_t>(p)].x);
          pp[o + 1] = static_cast<float>(perms[static_cast<size_t>(s)][static_cast<size_t>(p)].y);
        }
    }
    int64_t V = 0;
    for (const auto& inst : gt) V += static_cast<int64_t>(inst.points.size());
    at::Tensor verts = at::empty({V, 2}, at::kDouble);
    at::Tensor starts = at::empty({G + 1}, at::kLong);
    double* vp = verts.data_ptr<double>();
    int64_t* sp = starts.data_ptr<int64_t>();
    int64_t row = 0;
    for (int64_t g = 0; g < G; ++g) {
      sp[g] = row;
      for (const auto& q : gt[static_cast<size_t>(g)].points) {
        vp[2 * row] = q.x;
        vp[2 * row + 1] = q.y;
        ++row;
      }
    }
    sp[G] = row;
    t.labels.push_back(labels);
    t.points.push_back(pts);
    t.polyline_vertices.push_back(verts);
    t.polyline_starts.push_back(starts);
  }
}

void raster_targets(const std::vector<const std::vector<MapInstance>*>& gts, const DataConfig& cfg,
                    MapTargets& t) {
  map::RasterSpec spec;
  spec.height = cfg.bev_h;
  spec.width = cfg.bev_w;
  spec.thickness = cfg.raster_thickness;
  spec.num_points = cfg.num_points;
  spec.range = Range2d::from_pc_range(cfg.pc_range);
  spec.ped_crossing_label = -1;
  for (size_t i = 0; i < cfg.classes.size(); ++i)
    if (cfg.classes[i] == "ped_crossing") spec.ped_crossing_label = static_cast<int>(i);
  const int64_t B = static_cast<int64_t>(gts.size());
  t.semantic_mask = at::empty({B, spec.height, spec.width}, at::kLong);
  const size_t hw = static_cast<size_t>(spec.height) * static_cast<size_t>(spec.width);
  for (int64_t b = 0; b < B; ++b) {
    map::RasterTargets r = map::rasterize_instances(*gts[static_cast<size_t>(b)], spec);
    std::memcpy(t.semantic_mask.data_ptr<int64_t>() + b * static_cast<int64_t>(hw),
                r.semantic_mask.data(), hw * sizeof(int64_t));
    const int64_t M1 = static_cast<int64_t>(r.instance_masks.size());
    at::Tensor inst = at::empty({M1, spec.height, spec.width}, at::kByte);
    for (int64_t m = 0; m < M1; ++m)
      std::memcpy(inst.data_ptr<uint8_t>() + m * static_cast<int64_t>(hw),
                  r.instance_masks[static_cast<size_t>(m)].data(), hw);
    t.instance_masks.push_back(inst);
  }
}

// MapTRv2's auxiliary segmentation masks (data/map/aux_seg_targets.h): the
// BEV canvas is the raster grid, the perspective grid the padded batch
// images divided by pv_down_sample.
void aux_seg_targets(const std::vector<const FrameInfo*>& frames,
                     const std::vector<const std::vector<MapInstance>*>& gts,
                     const std::vector<std::vector<pipeline::ImageGeometry>>& geo, int64_t img_h,
                     int64_t img_w, const DataConfig& cfg, MapTargets& t) {
  const auto& a = cfg.aux_seg;
  const int64_t B = static_cast<int64_t>(gts.size());
  const int C = static_cast<int>(cfg.classes.size());
  if (a.bev) {
    map::BevSegSpec spec;
    spec.height = cfg.bev_h;
    spec.width = cfg.bev_w;
    spec.thickness = a.bev_thickness;
    spec.range = Range2d::from_pc_range(cfg.pc_range);
    spec.num_classes = C;
    t.bev_seg_mask = at::empty({B, C, spec.height, spec.width}, at::kByte);
    const size_t n = static_cast<size_t>(C) * spec.height * spec.width;
    for (int64_t b = 0; b < B; ++b) {
      const auto m = map::bev_seg_mask(*gts[static_cast<size_t>(b)], spec);
      std::memcpy(t.bev_seg_mask.data_ptr<uint8_t>() + b * static_cast<int64_t>(n), m.data(), n);
    }
  }
  if (a.pv) {
    map::PvSegSpec spec;
    spec.feat_h = static_cast<int>(img_h / a.pv_down_sample);
    spec.feat_w = static_cast<int>(img_w / a.pv_down_sample);
    spec.down_sample = a.pv_down_sample;
    spec.thickness = a.pv_thickness;
    spec.z = a.pv_z;
    spec.num_classes = C;
    const int64_t N = static_cast<int64_t>(frames[0]->cameras.size());
    t.pv_seg_mask = at::empty({B, N, C, spec.feat_h, spec.feat_w}, at::kByte);
    const size_t n = static_cast<size_t>(C) * spec.feat_h * spec.feat_w;
    for (int64_t b = 0; b < B; ++b)
      for (int64_t c = 0; c < N; ++c) {
        const auto bi = static_cast<size_t>(b), ci = static_cast<size_t>(c);
        const Eigen::Matrix4d P = geo[bi][ci].img_aug * frames[bi]->cameras[ci].model2img;
        const auto m = map::pv_seg_mask(*gts[bi], P, spec);
        std::memcpy(t.pv_seg_mask.data_ptr<uint8_t>() + (b * N + c) * static_cast<int64_t>(n),
                    m.data(), n);
      }
  }
}

// One (sample, camera) job of frame_batch: camera `bn` (= b·N + n) of the
// batch — its image decoded into fb.images[b][n] (zero padding to the
// batch's H × W), its matrices, and its depth map when `sweep` is given.
// `seed` seeds its photometric jitter; `tmp` is the thread's scratch.
void camera_inputs(const CameraInfo& c, const pipeline::ImageGeometry& g,
                   const pipeline::ImageOptions& opt, uint64_t seed,
                   const std::vector<pipeline::LidarPoint>* sweep, const DataConfig& cfg,
                   int64_t bn, std::vector<float>& tmp, FrameBatch& fb) {
  const int H = static_cast<int>(fb.images.size(3)), W = static_cast<int>(fb.images.size(4));
  const size_t plane = static_cast<size_t>(H) * static_cast<size_t>(W);
  std::mt19937_64 rng(seed);
  float* dst = fb.images.data_ptr<float>() + static_cast<size_t>(bn) * 3 * plane;
  if (g.padded_h == H && g.padded_w == W) {
    pipeline::load_image(c.image_path, opt, &rng, dst, g);
  } else {
    tmp.assign(static_cast<size_t>(3 * g.padded_h * g.padded_w), 0.0f);
    pipeline::load_image(c.image_path, opt, &rng, tmp.data(), g);
    for (int ch = 0; ch < 3; ++ch)
      for (int y = 0; y < g.padded_h; ++y)
        std::memcpy(dst + ch * plane + static_cast<size_t>(y) * W,
                    tmp.data() + (static_cast<size_t>(ch) * g.padded_h + y) * g.padded_w,
                    sizeof(float) * static_cast<size_t>(g.padded_w));
  }
  const Eigen::Matrix4d P = g.img_aug * c.model2img;
  put4(fb.model2img.data_ptr<float>() + bn * 16, P);
  put4(fb.cam2model.data_ptr<float>() + bn * 16, c.cam2model.matrix());
  put4(fb.img_aug.data_ptr<float>() + bn * 16, g.img_aug);
  put4(fb.cam2ego.data_ptr<float>() + bn * 16, c.cam2ego.matrix());
  float* kraw = fb.cam_intrinsics.data_ptr<float>() + bn * 9;
  for (int i = 0; i < 9; ++i) kraw[i] = static_cast<float>(c.intrinsics(i / 3, i % 3));
  const Eigen::Matrix3d K = g.img_aug.topLeftCorner<3, 3>() * c.intrinsics;
  float* kp = fb.intrinsics.data_ptr<float>() + bn * 9;
  for (int i = 0; i < 9; ++i) kp[i] = static_cast<float>(K(i / 3, i % 3));
  if (sweep)
    pipeline::depth_map(*sweep, P, H, W, cfg.depth_min, cfg.depth_max,
                        fb.depth.data_ptr<float>() + bn * static_cast<int64_t>(plane));
}

/// One time step of B samples: each sample's frame, the frame before it
/// (null for the oldest; for the can_bus deltas), its vector GT and its
/// seed, and which optional targets to build.
struct FrameRequest {
  std::vector<const FrameInfo*> frames, prevs;
  std::vector<const std::vector<MapInstance>*> gts;
  std::vector<uint64_t> seeds;
  bool with_rasters = false;
  bool with_depth = false;
  bool with_aux_seg = false;
};

FrameBatch frame_batch(const FrameRequest& req, const DataConfig& cfg, bool training) {
  const auto& frames = req.frames;
  const auto& prevs = req.prevs;
  const auto& gts = req.gts;
  const auto& seeds = req.seeds;
  const bool with_rasters = req.with_rasters, with_depth = req.with_depth;
  FrameBatch fb;
  const int64_t B = static_cast<int64_t>(frames.size());
  const int64_t N = static_cast<int64_t>(frames[0]->cameras.size());
  const pipeline::ImageOptions opt = image_options(cfg, training);
  std::vector<std::vector<pipeline::ImageGeometry>> geo(static_cast<size_t>(B));
  int H = 0, W = 0;
  for (int64_t b = 0; b < B; ++b) {
    const FrameInfo& f = *frames[static_cast<size_t>(b)];
    DTCL_CHECK(static_cast<int64_t>(f.cameras.size()) == N, ErrorKind::kData, f.token,
               "sample has ", f.cameras.size(), " cameras, the batch has ", N);
    DTCL_CHECK(N > 0, ErrorKind::kData, f.token, "sample has no cameras");
    for (const CameraInfo& c : f.cameras) {
      DTCL_CHECK(c.width > 0 && c.height > 0, ErrorKind::kData, f.token, "camera ", c.name,
                 " has no image size");
      geo[static_cast<size_t>(b)].push_back(pipeline::image_geometry(c.width, c.height, opt));
      H = std::max(H, geo[static_cast<size_t>(b)].back().padded_h);
      W = std::max(W, geo[static_cast<size_t>(b)].back().padded_w);
    }
  }
  fb.images = at::zeros({B, N, 3, H, W}, at::kFloat);
  fb.model2img = at::empty({B, N, 4, 4}, at::kFloat);
  fb.intrinsics = at::zeros({B, N, 3, 3}, at::kFloat);
  fb.cam2model = at::empty({B, N, 4, 4}, at::kFloat);
  fb.img_aug = at::empty({B, N, 4, 4}, at::kFloat);
  fb.cam_intrinsics = at::empty({B, N, 3, 3}, at::kFloat);
  fb.cam2ego = at::empty({B, N, 4, 4}, at::kFloat);
  fb.model2ego = at::empty({B, 4, 4}, at::kFloat);
  fb.can_bus = at::empty({B, 18}, at::kFloat);
  if (with_depth) fb.depth = at::zeros({B, N, H, W}, at::kFloat);
  for (int64_t b = 0; b < B; ++b) {
    const FrameInfo& f = *frames[static_cast<size_t>(b)];
    fb.tokens.push_back(f.token);
    can_bus(f, prevs[static_cast<size_t>(b)], fb.can_bus.data_ptr<float>() + b * 18);
    put4(fb.model2ego.data_ptr<float>() + b * 16, f.model2ego.matrix());
  }
  // The decoding work runs on data.num_workers threads: one job per
  // sample's LiDAR sweep, then one per (sample, camera) image. Each image's
  // augmentation draws from its own seeded generator, so the pixels do not
  // depend on the thread count.
  const int threads = std::max(1, cfg.num_workers);
  std::vector<std::vector<pipeline::LidarPoint>> sweeps(with_depth ? static_cast<size_t>(B) : 0);
  parallel_for(sweeps.size(), threads, [&](size_t b) { sweeps[b] = read_lidar_sweep(*frames[b]); });
  parallel_for_with_state(
      static_cast<size_t>(B * N), threads, [] { return std::vector<float>(); },
      [&](std::vector<float>& tmp, size_t job) {
        const size_t b = job / static_cast<size_t>(N), n = job % static_cast<size_t>(N);
        camera_inputs(frames[b]->cameras[n], geo[b][n], opt, mix_seed(seeds[b], 0xC0FFEE + n),
                      with_depth ? &sweeps[b] : nullptr, cfg, static_cast<int64_t>(job), tmp, fb);
      });
  vector_targets(gts, seeds, cfg, fb.targets);
  if (with_rasters) raster_targets(gts, cfg, fb.targets);
  if (req.with_aux_seg) aux_seg_targets(frames, gts, geo, H, W, cfg, fb.targets);
  return fb;
}

}  // namespace

uint64_t epoch_seed(uint64_t seed, int64_t epoch) {
  return mix_seed(seed, static_cast<uint64_t>(epoch) + 0x5EED);
}

Batch collate(const std::vector<Sample>& samples, const std::vector<size_t>& sample_ids,
              const DataConfig& cfg, bool training, uint64_t epoch_seed) {
  DTCL_CHECK(!samples.empty(), ErrorKind::kRuntime, "collate",
             "expected at least one sample, got none");
  DTCL_CHECK(samples.size() == sample_ids.size(), ErrorKind::kRuntime, "collate",
             "expected one sample id per sample, got ", sample_ids.size(), " ids for ",
             samples.size(), " samples");
  Batch out;
  const size_t B = samples.size();
  // The samples' history frames, of which the first cfg.history_frames are
  // collated (evaluation without temporal fusion asks for none). The
  // can_bus deltas always refer to the sample's previous frame, collated or
  // not, so a frame's inputs do not depend on how much history is batched.
  const size_t available = samples[0].history.size();
  const size_t K = std::min(available, static_cast<size_t>(std::max(0, cfg.history_frames)));
  FrameRequest req;
  auto& frames = req.frames;
  auto& prevs = req.prevs;
  auto& gts = req.gts;
  auto& seeds = req.seeds;
  for (size_t b = 0; b < B; ++b) {
    const Sample& s = samples[b];
    DTCL_CHECK(s.history.size() == available, ErrorKind::kData, s.current.token, "sample has ",
               s.history.size(), " history frames, the batch has ", available);
    frames.push_back(&s.current);
    prevs.push_back(available > 0 ? &s.history[0] : nullptr);
    gts.push_back(&s.gt);
    seeds.push_back(mix_seed(epoch_seed, sample_ids[b] * 64));
  }
  req.with_rasters = cfg.rasters;
  req.with_depth = cfg.depth;
  req.with_aux_seg = cfg.aux_seg.bev || cfg.aux_seg.pv;
  out.current = frame_batch(req, cfg, training);
  // History frames: sensor inputs and vector GT only.
  req.with_rasters = req.with_depth = req.with_aux_seg = false;
  for (size_t k = 0; k < K; ++k) {
    frames.clear();
    prevs.clear();
    gts.clear();
    seeds.clear();
    for (size_t b = 0; b < B; ++b) {
      const Sample& s = samples[b];
      frames.push_back(&s.history[k]);
      prevs.push_back(k + 1 < available ? &s.history[k + 1] : nullptr);
      gts.push_back(k < s.history_gt.size() ? &s.history_gt[k] : &s.gt);
      seeds.push_back(mix_seed(epoch_seed, sample_ids[b] * 64 + k + 1));
    }
    out.history.push_back(frame_batch(req, cfg, training));
  }
  const int64_t Bi = static_cast<int64_t>(B), Ki = static_cast<int64_t>(K);
  out.history2current = at::empty({Bi, Ki, 4, 4}, at::kFloat);
  out.history2current_se2 = at::empty({Bi, Ki, 3, 3}, at::kFloat);
  for (size_t b = 0; b < B; ++b)
    for (size_t k = 0; k < K; ++k) {
      const int64_t i = static_cast<int64_t>(b * K + k);
      put4(out.history2current.data_ptr<float>() + i * 16, samples[b].history2current[k].matrix());
      const Eigen::Matrix3d m = samples[b].history2current_se2[k].matrix();
      float* p = out.history2current_se2.data_ptr<float>() + i * 9;
      for (int j = 0; j < 9; ++j) p[j] = static_cast<float>(m(j / 3, j % 3));
    }
  return out;
}

}  // namespace dtcl::data
