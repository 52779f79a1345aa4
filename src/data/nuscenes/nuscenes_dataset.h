// nuScenes as a data::Dataset: the key frames of a split (scene-name lists),
// each with its 6 cameras in MapTR's order, calibration, history key frames
// and MapTR-exact vector GT from the map expansion.
//
//   DataConfig cfg;  cfg.root = "/data/nuscenes";  cfg.version = "v1.0-mini";
//   NuScenesDataset ds(cfg, "mini_val");
//   data::Sample s = ds.sample(0);
//
// Splits come from cfg.splits_file (JSON {split: [scene names]}) or the
// official lists built in; with the built-in lists and version v1.0-mini, "train"/"val" mean
// mini_train/mini_val. Frames: model frame = the key frame's LIDAR_TOP.
// With data.can_bus (auto / required) and the CAN-bus expansion present, every
// frame carries MapTR's can_bus (FrameInfo::can_bus) with [7:16] from the
// expansion's pose messages (nuscenes/can_bus_expansion.h); the pose files of
// the split's scenes are read and checked once, at construction.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "data/dataset.h"
#include "data/map/nusc_map.h"
#include "data/nuscenes/nuscenes_db.h"

namespace dtcl::data::nusc {

/// MapTR's camera order.
const std::vector<std::string>& default_cameras();

/// Scene names of `split` from a splits JSON file ({split: [scenes]}; the
/// geographic scheme reads its "geographic" object of the same form) or,
/// with "", the built-in lists of `scheme`: the official ones, or
/// StreamMapNet's geographic train / val.
std::vector<std::string> split_scenes(const std::string& splits_file, const std::string& split,
                                      const std::string& version,
                                      SplitScheme scheme = SplitScheme::kOriginal);

class NuScenesDataset : public Dataset {
 public:
  /// Loads the tables and the split; each location's map expansion is
  /// loaded on the first sample that needs it. With cfg.skip_bad_samples, samples lacking a camera
  /// or the lidar are dropped and counted (warning); otherwise they throw. The GT is computed on
  /// the fly unless a prepare cache is attached (data::make_dataset does that).
  NuScenesDataset(const DataConfig& cfg, const std::string& split);
  /// Same over an already loaded database (shared, e.g. by benchmarks).
  NuScenesDataset(const DataConfig& cfg, const std::string& split,
                  std::shared_ptr<const NuScenesDb> db);

  std::string name() const override;
  size_t size() const override { return keys_.size(); }
  Sample sample(size_t i) const override;
  const std::vector<std::string>& class_names() const override { return cfg_.classes; }
  std::vector<double> range() const override { return cfg_.pc_range; }
  std::string sample_token(size_t i) const override;

  /// The frame metadata of sample row `s` (no GT). Throws naming the token.
  FrameInfo frame(uint32_t s, int frame_index) const;
  /// The vector GT of a frame (raw clipped vertices, model frame).
  std::vector<MapInstance> frame_gt(const FrameInfo& f) const;

  const NuScenesDb& db() const { return *db_; }
  size_t skipped() const { return skipped_; }

 private:
  struct Key {
    uint32_t sample;
    int frame_index;
    std::vector<uint32_t> history;  ///< sample rows k+1 steps back (clamped)
  };
  void build(const std::string& split);
  /// Fills can_signals_ for every sample of `scenes` per data.can_bus.
  void load_can_bus(const std::vector<uint32_t>& scenes);

  DataConfig cfg_;
  std::string split_;
  std::shared_ptr<const NuScenesDb> db_;
  std::vector<Key> keys_;
  /// can_bus[7:16] by sample row; empty when the expansion is not used.
  std::unordered_map<uint32_t, CanSignals> can_signals_;
  mutable std::mutex maps_mutex_;  ///< guards maps_ (loaded on first use)
  mutable std::map<std::string, std::shared_ptr<const map::NuscMap>> maps_;
  size_t skipped_ = 0;
};

}  // namespace dtcl::data::nusc
