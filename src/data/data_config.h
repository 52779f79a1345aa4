// Dataset configuration (the `data:` section of a config file).
#pragma once

#include <string>
#include <vector>

#include "core/config/schema.h"
#include "data/av2/av2_config.h"

namespace dtcl::data {

enum class DatasetKind { kNuScenes, kArgoverse2 };
DTCL_CONFIG_ENUM(DatasetKind, {DatasetKind::kNuScenes, "nuscenes"},
                 {DatasetKind::kArgoverse2, "av2"})

struct DataConfig {
  DatasetKind dataset = DatasetKind::kNuScenes;
  std::string root;            ///< dataset root directory
  std::string version = "v1.0-trainval";
  std::string splits_file;     ///< JSON of scene-name splits; empty = built in
  std::string train_split = "train";
  std::string val_split = "val";
  std::string cache_dir;       ///< `dtcl prepare` output; empty = <root>/.dtcl_cache
  /// Model-frame range [xmin, ymin, xmax, ymax] in metres.
  std::vector<double> pc_range{-15.0, -30.0, 15.0, 30.0};
  std::vector<std::string> classes{"divider", "ped_crossing", "boundary"};
  int num_points = 20;         ///< fixed points per GT instance
  int history_frames = 1;      ///< previous key frames per sample
  int batch_size = 1;
  int num_workers = 2;
  Av2Config av2;               ///< Argoverse 2 specifics

  template <class V>
  void visit(V& v) {
    v("dataset", dataset, "nuscenes | av2");
    v("root", root, "dataset root directory");
    v("version", version, "table version folder, e.g. v1.0-trainval");
    v("splits_file", splits_file, "scene-name splits JSON");
    v("train_split", train_split, "split used for training");
    v("val_split", val_split, "split used for evaluation");
    v("cache_dir", cache_dir, "prepare cache directory");
    v("pc_range", pc_range, "[xmin, ymin, xmax, ymax] metres");
    v("classes", classes, "map class names, in label order");
    v("num_points", num_points, "points per GT instance");
    v("history_frames", history_frames, "previous key frames per sample");
    v("batch_size", batch_size, "samples per batch per process");
    v("num_workers", num_workers, "loader threads");
    v("av2", av2, "Argoverse 2 specifics");
  }

  void validate(const config::Key& k) const {
    config::require(pc_range.size() == 4, k / "pc_range",
                    "expected 4 values [xmin, ymin, xmax, ymax], got ", pc_range.size());
    config::require(pc_range[0] < pc_range[2] && pc_range[1] < pc_range[3],
                    k / "pc_range", "expected xmin < xmax and ymin < ymax");
    config::require(!classes.empty(), k / "classes", "needs at least one class");
    config::require(num_points >= 2, k / "num_points", "must be >= 2, got ", num_points);
    config::require(history_frames >= 0, k / "history_frames", "must be >= 0, got ",
                    history_frames);
    config::require(batch_size >= 1, k / "batch_size", "must be >= 1, got ", batch_size);
    config::require(num_workers >= 0, k / "num_workers", "must be >= 0, got ", num_workers);
  }
};

}  // namespace dtcl::data
