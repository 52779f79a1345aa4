#include "data/loader/data_loader.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "core/error.h"
#include "core/log.h"
#include "core/random.h"
#include "data/av2/av2_log.h"
#include "data/can_bus.h"
#include "data/map/instance_targets.h"
#include "data/map/raster_targets.h"
#include "data/pipeline/image_pipeline.h"
#include "data/pipeline/lidar_depth.h"

namespace dtcl::data {
namespace {

// splitmix64: decorrelates (seed, epoch, sample, slot) into rng seeds.
uint64_t mix(uint64_t a, uint64_t b) {
  uint64_t z = a + 0x9E3779B97F4A7C15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// The key frame's LiDAR returns in the model frame: nuScenes `.pcd.bin`
// (LIDAR_TOP = model frame) or an Argoverse 2 `.feather` sweep (float16
// x y z in the ego frame = model frame).
std::vector<pipeline::LidarPoint> lidar_points(const std::string& path) {
  const std::string ext = ".feather";
  if (path.size() < ext.size() || path.compare(path.size() - ext.size(), ext.size(), ext) != 0)
    return pipeline::read_pcd_bin(path);
  const av2::LidarSweep s = av2::read_sweep(path);
  std::vector<pipeline::LidarPoint> pts(s.xyz.size() / 3);
  for (size_t i = 0; i < pts.size(); ++i) {
    const float intensity = i < s.intensity.size() ? static_cast<float>(s.intensity[i]) : 0.0f;
    pts[i] = {s.xyz[3 * i], s.xyz[3 * i + 1], s.xyz[3 * i + 2], intensity, 0.0f};
  }
  return pts;
}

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
      const auto perms = map::equivalent_orderings(gt[static_cast<size_t>(g)].points, P, S, box, rng);
      for (int s = 0; s < S; ++s)
        for (int p = 0; p < P; ++p) {
          const size_t o = ((static_cast<size_t>(g) * S + s) * P + p) * 2;
          pp[o] = static_cast<float>(perms[static_cast<size_t>(s)][static_cast<size_t>(p)].x);
          pp[o + 1] = static_cast<float>(perms[static_cast<size_t>(s)][static_cast<size_t>(p)].y);
        }
    }
    t.labels.push_back(labels);
    t.points.push_back(pts);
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

// Sensor tensors and vector GT of one time step for B samples.
FrameBatch frame_batch(const std::vector<const FrameInfo*>& frames,
                       const std::vector<const FrameInfo*>& prevs,
                       const std::vector<const std::vector<MapInstance>*>& gts,
                       const std::vector<uint64_t>& seeds, const DataConfig& cfg, bool training,
                       bool with_rasters, bool with_depth) {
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
  float* img = fb.images.data_ptr<float>();
  const size_t plane = static_cast<size_t>(H) * static_cast<size_t>(W);
  std::vector<float> tmp;
  for (int64_t b = 0; b < B; ++b) {
    const FrameInfo& f = *frames[static_cast<size_t>(b)];
    fb.tokens.push_back(f.token);
    can_bus(f, prevs[static_cast<size_t>(b)], fb.can_bus.data_ptr<float>() + b * 18);
    put4(fb.model2ego.data_ptr<float>() + b * 16, f.model2ego.matrix());
    std::mt19937_64 rng(mix(seeds[static_cast<size_t>(b)], 0xC0FFEE));
    std::vector<pipeline::LidarPoint> pts;
    if (with_depth) pts = lidar_points(f.lidar_path);
    for (int64_t n = 0; n < N; ++n) {
      const CameraInfo& c = f.cameras[static_cast<size_t>(n)];
      const pipeline::ImageGeometry& g = geo[static_cast<size_t>(b)][static_cast<size_t>(n)];
      float* dst = img + static_cast<size_t>(b * N + n) * 3 * plane;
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
      const int64_t bn = b * N + n;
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
      if (with_depth)
        pipeline::depth_map(pts, P, H, W, cfg.depth_min, cfg.depth_max,
                            fb.depth.data_ptr<float>() + bn * static_cast<int64_t>(plane));
    }
  }
  vector_targets(gts, seeds, cfg, fb.targets);
  if (with_rasters) raster_targets(gts, cfg, fb.targets);
  return fb;
}

}  // namespace

LoaderOptions LoaderOptions::from_config(const DataConfig& cfg, bool training) {
  LoaderOptions o;
  o.batch_size = cfg.batch_size;
  o.num_workers = cfg.num_workers;
  o.shuffle = training;
  o.training = training;
  o.skip_empty_gt = training;
  return o;
}

uint64_t epoch_seed(uint64_t seed, int64_t epoch) {
  return mix(seed, static_cast<uint64_t>(epoch) + 0x5EED);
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
  std::vector<const FrameInfo*> frames, prevs;
  std::vector<const std::vector<MapInstance>*> gts;
  std::vector<uint64_t> seeds;
  for (size_t b = 0; b < B; ++b) {
    const Sample& s = samples[b];
    DTCL_CHECK(s.history.size() == available, ErrorKind::kData, s.current.token, "sample has ",
               s.history.size(), " history frames, the batch has ", available);
    frames.push_back(&s.current);
    prevs.push_back(available > 0 ? &s.history[0] : nullptr);
    gts.push_back(&s.gt);
    seeds.push_back(mix(epoch_seed, sample_ids[b] * 64));
  }
  out.current = frame_batch(frames, prevs, gts, seeds, cfg, training, cfg.rasters, cfg.depth);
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
      seeds.push_back(mix(epoch_seed, sample_ids[b] * 64 + k + 1));
    }
    out.history.push_back(frame_batch(frames, prevs, gts, seeds, cfg, training, false, false));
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

DataLoader::DataLoader(std::shared_ptr<const Dataset> dataset, const DataConfig& cfg,
                       LoaderOptions opt)
    : ds_(std::move(dataset)), cfg_(cfg), opt_(opt) {
  DTCL_CHECK(opt_.batch_size >= 1, ErrorKind::kConfig, "data.batch_size", "must be >= 1, got ",
             opt_.batch_size);
  DTCL_CHECK(opt_.world_size >= 1 && opt_.rank >= 0 && opt_.rank < opt_.world_size,
             ErrorKind::kConfig, "rank", "expected 0 <= rank < world_size, got rank ", opt_.rank,
             " of ", opt_.world_size);
  start_epoch(0);
}

DataLoader::~DataLoader() { stop(); }

std::vector<size_t> DataLoader::shard_indices(int64_t epoch) const {
  const size_t n = ds_->size();
  std::vector<size_t> idx(n);
  std::iota(idx.begin(), idx.end(), size_t{0});
  if (opt_.shuffle) {
    std::mt19937_64 rng(mix(opt_.seed, static_cast<uint64_t>(epoch)));
    shuffle(idx, rng);
  }
  const size_t w = static_cast<size_t>(opt_.world_size);
  std::vector<size_t> shard;
  if (n == 0) return shard;
  const size_t total = (n + w - 1) / w * w;
  for (size_t i = static_cast<size_t>(opt_.rank); i < total; i += w) shard.push_back(idx[i % n]);
  return shard;
}

int64_t DataLoader::batches_per_epoch() const { return num_batches_; }

void DataLoader::stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_space_.notify_all();
  cv_ready_.notify_all();
  for (std::thread& t : workers_) t.join();
  workers_.clear();
  stopping_ = false;
}

void DataLoader::start_epoch(int64_t epoch) {
  stop();
  order_ = shard_indices(epoch);
  epoch_seed_ = epoch_seed(opt_.seed, epoch);
  const int64_t n = static_cast<int64_t>(order_.size()), B = opt_.batch_size;
  num_batches_ = opt_.drop_last ? n / B : (n + B - 1) / B;
  next_out_ = 0;
  next_task_ = 0;
  ready_.clear();
  for (int i = 0; i < opt_.num_workers; ++i) workers_.emplace_back([this] { worker(); });
}

DataLoader::Result DataLoader::build(int64_t batch_index) {
  Result r;
  try {
    const size_t b0 = static_cast<size_t>(batch_index * opt_.batch_size);
    const size_t b1 = std::min(order_.size(), b0 + static_cast<size_t>(opt_.batch_size));
    std::vector<Sample> samples;
    std::vector<size_t> ids;
    for (size_t i = b0; i < b1; ++i) {
      try {
        Sample s = ds_->sample(order_[i]);
        if (opt_.skip_empty_gt && s.gt.empty()) {
          ++skipped_;
          continue;
        }
        samples.push_back(std::move(s));
        ids.push_back(order_[i]);
      } catch (const Error&) {
        if (!cfg_.skip_bad_samples) throw;
        ++skipped_;
      }
    }
    if (samples.empty()) {
      r.done = true;  // nothing left of this batch
      return r;
    }
    try {
      r.batch = collate(samples, ids, cfg_, opt_.training, epoch_seed_);
    } catch (const Error&) {
      if (!cfg_.skip_bad_samples) throw;
      // Find the bad samples one by one and keep the rest.
      std::vector<Sample> good;
      std::vector<size_t> good_ids;
      for (size_t i = 0; i < samples.size(); ++i) {
        try {
          collate({samples[i]}, {ids[i]}, cfg_, opt_.training, epoch_seed_);
          good.push_back(samples[i]);
          good_ids.push_back(ids[i]);
        } catch (const Error&) {
          ++skipped_;
        }
      }
      if (good.empty()) {
        r.done = true;
        return r;
      }
      r.batch = collate(good, good_ids, cfg_, opt_.training, epoch_seed_);
    }
  } catch (...) {
    r.error = std::current_exception();
  }
  return r;
}

void DataLoader::worker() {
  for (;;) {
    int64_t t;
    {
      std::unique_lock<std::mutex> lock(mu_);
      t = next_task_;
      cv_space_.wait(lock, [&] {
        return stopping_ || t >= num_batches_ || t < next_out_ + opt_.prefetch_batches;
      });
      if (stopping_ || t >= num_batches_) return;
      t = next_task_++;
      if (t >= num_batches_) return;
    }
    Result r = build(t);
    {
      std::lock_guard<std::mutex> lock(mu_);
      ready_[t] = std::move(r);
    }
    cv_ready_.notify_all();
  }
}

bool DataLoader::next(Batch& out) {
  for (;;) {
    if (next_out_ >= num_batches_) return false;
    Result r;
    if (workers_.empty()) {
      r = build(next_out_);
    } else {
      std::unique_lock<std::mutex> lock(mu_);
      cv_ready_.wait(lock, [&] { return ready_.count(next_out_) > 0; });
      r = std::move(ready_[next_out_]);
      ready_.erase(next_out_);
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++next_out_;
    }
    cv_space_.notify_all();
    if (r.error) std::rethrow_exception(r.error);
    if (r.done) continue;
    out = std::move(r.batch);
    return true;
  }
}

}  // namespace dtcl::data
