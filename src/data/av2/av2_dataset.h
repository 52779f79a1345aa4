// Argoverse 2 sensor dataset as a data::Dataset (shared/spec/data.md §4):
// every log of `<root>/sensor/<split>/` (or `<root>/<split>/`), or the logs
// data.splits_file lists for the split (split_log_dirs), minus the 6
// excluded logs, one sample per synchronised lidar sweep, every
// `av2.train_interval`-th sweep on the training split and every
// `av2.val_interval`-th on the others. Model frame = the ego frame at the
// sweep (x forward, y left), range 60 × 30 m; GT by av2_gt.h.
//
//   DataConfig cfg;  cfg.dataset = DatasetKind::kArgoverse2;  cfg.root = "/data/av2";
//   cfg.pc_range = {-30, -15, 30, 15};
//   Av2Dataset ds(cfg, "val");
//   data::Sample s = ds.sample(0);
//
// History: history[k] is the sample k+1 steps back *at the split's
// interval* (10 Hz / interval) in the same log, the first frame repeated at
// a log start. Images are loaded by the pipeline with av2_image_geometry().
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "data/av2/av2_log.h"
#include "data/av2/av2_map.h"
#include "data/dataset.h"

namespace dtcl::data::av2 {

/// The directory holding the split's logs: `<root>/sensor/<split>` if it
/// exists, else `<root>/<split>`; throws dtcl::Error(kData) if neither does.
std::string split_dir(const std::string& root, const std::string& split);

/// The log directories of `split`, sorted by log id: every log of its
/// directory (split_dir), or with data.splits_file the logs it lists under
/// the split's name (its "geographic" object with data.split_scheme
/// geographic: StreamMapNet's location-disjoint split), each found under
/// any of the root's train / val / test directories. The excluded logs are
/// left out with av2.exclude_failed_logs. Throws dtcl::Error(kData) for a
/// listed log that is not there or listed twice.
std::vector<std::string> split_log_dirs(const DataConfig& cfg, const std::string& split);

class Av2Dataset : public Dataset {
 public:
  /// Indexes every log of the split (calibration, poses, sensor files); the
  /// maps are read on the first sample of each log.
  Av2Dataset(const DataConfig& cfg, const std::string& split);

  /// The geographic scheme names other logs under the same split names.
  std::string name() const override {
    return "av2:" + split_ + (cfg_.split_scheme == SplitScheme::kGeographic ? ":geographic" : "");
  }
  size_t size() const override { return keys_.size(); }
  Sample sample(size_t i) const override;
  const std::vector<std::string>& class_names() const override { return cfg_.classes; }
  std::vector<double> range() const override { return cfg_.pc_range; }
  std::string sample_token(size_t i) const override;

  const std::vector<Av2Log>& logs() const { return logs_; }
  /// Frame metadata of frame `f` of log `l` (no GT).
  FrameInfo frame(size_t l, size_t f) const;
  /// Vector GT of frame `f` of log `l` (raw clipped vertices, ego frame).
  std::vector<MapInstance> frame_gt(size_t l, size_t f) const;
  /// Sweeps dropped because a camera image was missing (all logs).
  int num_dropped() const { return dropped_; }

 private:
  struct Key {
    size_t log;
    size_t frame;                 ///< index into logs_[log].frames()
    std::vector<size_t> history;  ///< frame indices k+1 steps back (clamped)
  };
  std::shared_ptr<const Av2Map> map_of(size_t l) const;
  /// GT of frame `f` of log `l` (token fi.token): cached or computed.
  std::vector<MapInstance> gt_of(const FrameInfo& fi, size_t l, size_t f) const;

  DataConfig cfg_;
  std::string split_;
  std::vector<Av2Log> logs_;
  std::vector<Key> keys_;
  int dropped_ = 0;
  mutable std::mutex maps_mutex_;
  mutable std::map<size_t, std::shared_ptr<const Av2Map>> maps_;
};

}  // namespace dtcl::data::av2
