#include "data/av2/av2_dataset.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/log.h"
#include "data/av2/av2_gt.h"
#include "data/splits_file.h"

namespace dtcl::data::av2 {

namespace fs = std::filesystem;

std::string split_dir(const std::string& root, const std::string& split) {
  for (const std::string& d : {root + "/sensor/" + split, root + "/" + split}) {
    std::error_code ec;
    if (fs::is_directory(d, ec)) return d;
  }
  DTCL_FAIL(ErrorKind::kData, root, "no Argoverse 2 split '", split, "' (expected ", root,
            "/sensor/", split, "/<log_id>/)");
}

namespace {

/// The listed log `id`'s directory: the first of `<root>/sensor/<d>/<id>`
/// and `<root>/<d>/<id>` for d = train, val, test that exists (a
/// location-disjoint split draws logs from every official split).
std::string find_listed_log(const DataConfig& cfg, const std::string& id) {
  for (const char* d : {"train", "val", "test"}) {
    for (const std::string& dir :
         {cfg.root + "/sensor/" + d + "/" + id, cfg.root + "/" + d + "/" + id}) {
      std::error_code ec;
      if (fs::is_directory(dir, ec)) return dir;
    }
  }
  DTCL_FAIL(ErrorKind::kData, cfg.splits_file, "log '", id, "' is listed but not under ", cfg.root,
            "/sensor/{train,val,test}/ or ", cfg.root, "/{train,val,test}/");
}

}  // namespace

std::vector<std::string> split_log_dirs(const DataConfig& cfg, const std::string& split) {
  std::vector<std::string> log_dirs;
  if (!cfg.splits_file.empty()) {
    std::set<std::string> seen;
    for (const std::string& id : read_split_list(cfg.splits_file, split, cfg.split_scheme)) {
      DTCL_CHECK(seen.insert(id).second, ErrorKind::kData, cfg.splits_file, "log '", id,
                 "' is listed twice in split '", split, "'");
      if (cfg.av2.exclude_failed_logs && is_excluded_log(id)) continue;
      log_dirs.push_back(find_listed_log(cfg, id));
    }
  } else {
    for (const auto& e : fs::directory_iterator(split_dir(cfg.root, split))) {
      if (!e.is_directory()) continue;
      const std::string id = e.path().filename().string();
      if (cfg.av2.exclude_failed_logs && is_excluded_log(id)) continue;
      log_dirs.push_back(e.path().string());
    }
  }
  // By log id, wherever the logs are (the order of directory listings).
  std::sort(log_dirs.begin(), log_dirs.end(), [](const std::string& a, const std::string& b) {
    return fs::path(a).filename() < fs::path(b).filename();
  });
  return log_dirs;
}

Av2Dataset::Av2Dataset(const DataConfig& cfg, const std::string& split) : cfg_(cfg), split_(split) {
  const std::vector<std::string> log_dirs = split_log_dirs(cfg, split);
  Av2LogOptions opt;
  if (!cfg.cameras.empty()) opt.cameras = cfg.cameras;
  opt.sync_tolerance_ns = static_cast<int64_t>(std::llround(cfg.av2.sync_tolerance_ms * 1e6));
  const size_t interval =
      static_cast<size_t>(split == cfg.train_split ? cfg.av2.train_interval : cfg.av2.val_interval);
  for (const std::string& d : log_dirs) {
    logs_.emplace_back(d, opt);
    const Av2Log& log = logs_.back();
    dropped_ += log.num_dropped();
    for (size_t f = 0; f < log.frames().size(); f += interval) {
      Key k{logs_.size() - 1, f, {}};
      for (int h = 1; h <= cfg.history_frames; ++h) {
        const size_t back = static_cast<size_t>(h) * interval;
        k.history.push_back(f >= back ? f - back : f % interval);
      }
      keys_.push_back(std::move(k));
    }
  }
  if (dropped_ > 0) {
    log::warn("av2 ", split, ": ", dropped_,
              " lidar sweeps dropped (a ring camera had no image within ",
              cfg.av2.sync_tolerance_ms, " ms)");
  }
}

FrameInfo Av2Dataset::frame(size_t l, size_t f) const {
  return logs_.at(l).frame_info(logs_.at(l).frames().at(f), static_cast<int>(f));
}

std::shared_ptr<const Av2Map> Av2Dataset::map_of(size_t l) const {
  {
    std::lock_guard<std::mutex> lock(maps_mutex_);
    auto it = maps_.find(l);
    if (it != maps_.end()) return it->second;
  }
  // Parse outside the lock; a concurrent duplicate parse is harmless.
  auto m = std::make_shared<const Av2Map>(read_av2_map(logs_.at(l).map_path()));
  std::lock_guard<std::mutex> lock(maps_mutex_);
  return maps_.emplace(l, std::move(m)).first->second;
}

std::vector<MapInstance> Av2Dataset::frame_gt(size_t l, size_t f) const {
  Av2GtOptions opt;
  opt.rules = parse_av2_gt_rules(cfg_.av2.gt_rules, "data.av2.gt_rules");
  opt.range = cfg_.pc_range;
  opt.classes = cfg_.classes;
  const Av2Log& log = logs_.at(l);
  return extract_av2_gt(*map_of(l), log.poses().at(log.frames().at(f).lidar_ns), opt);
}

std::string Av2Dataset::sample_token(size_t i) const {
  const Key& k = keys_.at(i);
  return frame(k.log, k.frame).token;
}

std::vector<MapInstance> Av2Dataset::gt_of(const FrameInfo& fi, size_t l, size_t f) const {
  if (const auto* cached = cached_gt(fi.token)) return *cached;
  return frame_gt(l, f);
}

Sample Av2Dataset::sample(size_t i) const {
  if (i >= keys_.size()) {
    throw std::out_of_range("Av2Dataset::sample: index " + std::to_string(i) + " of " +
                            std::to_string(keys_.size()));
  }
  const Key& k = keys_[i];
  Sample s;
  s.current = frame(k.log, k.frame);
  s.gt = gt_of(s.current, k.log, k.frame);
  const Pose3 global2current = s.current.ego2global.inverse();
  for (size_t h : k.history) {
    FrameInfo hf = frame(k.log, h);
    Pose3 h2c = global2current * hf.ego2global;  // model frame = ego frame
    s.history2current.push_back(h2c);
    s.history2current_se2.push_back(Pose2::from_pose3(h2c));
    s.history_gt.push_back(gt_of(hf, k.log, h));
    s.history.push_back(std::move(hf));
  }
  return s;
}

}  // namespace dtcl::data::av2
