// Dataset configuration (the `data:` section of a config file).
#pragma once

#include <string>
#include <vector>

#include "core/config/schema.h"
#include "data/av2_config.h"

namespace dtcl::data {

enum class DatasetKind { kNuScenes, kArgoverse2 };
DTCL_CONFIG_ENUM(DatasetKind, {DatasetKind::kNuScenes, "nuscenes"},
                 {DatasetKind::kArgoverse2, "av2"})

/// Where can_bus[7:16] (CAN accel / rotation rate / velocity) come from on
/// nuScenes: the CAN-bus expansion's pose messages as MapTR's info converter
/// picks them (nuscenes/can_bus_expansion.h), or zeros.
enum class CanBusSource {
  kAuto,      ///< the expansion when its folder exists, zeros otherwise
  kNone,      ///< zeros
  kRequired,  ///< the expansion; a missing folder is an error
};
DTCL_CONFIG_ENUM(CanBusSource, {CanBusSource::kAuto, "auto"}, {CanBusSource::kNone, "none"},
                 {CanBusSource::kRequired, "required"})

/// Which scene lists the split names (train / val) select.
enum class SplitScheme {
  kOriginal,  ///< the dataset's official splits (nuscenes-devkit; AV2's folders)
  /// StreamMapNet's geographically disjoint split (data/splits/README.md);
  /// with data.splits_file, the file's "geographic" object (a synthetic
  /// world of several towns, `dtcl synth --towns N`).
  kGeographic,
};
DTCL_CONFIG_ENUM(SplitScheme, {SplitScheme::kOriginal, "original"},
                 {SplitScheme::kGeographic, "geographic"})

/// MapTRv2's auxiliary segmentation targets (data/map/aux_seg_targets.h;
/// the dataset's `aux_seg` with VectorizedLocalMap's drawing constants).
struct AuxSegDataConfig {
  bool bev = false;         ///< BEV masks of the GT lines on the bev_h x bev_w canvas
  bool pv = false;          ///< per-camera masks of the GT lines on the feature grid
  int bev_thickness = 3;    ///< MapTRv2 VectorizedLocalMap thickness (default 3)
  int pv_thickness = 1;     ///< MapTRv2 aux_seg pv_thickness
  int pv_down_sample = 32;  ///< MapTRv2 feat_down_sample: image pixels per feature cell
  /// Model-frame height the 2-D GT lines are projected at (MapTRv2's
  /// nuScenes constant -1.6 m in the LiDAR frame; its AV2 lines carry their
  /// own z, which our 2-D GT does not).
  double pv_z = -1.6;

  template <class V>
  void visit(V& v) {
    v("bev", bev, "produce MapTRv2 BEV segmentation masks");
    v("pv", pv, "produce MapTRv2 perspective (per-camera) segmentation masks");
    v("bev_thickness", bev_thickness, "BEV mask line thickness (pixels)");
    v("pv_thickness", pv_thickness, "perspective mask line thickness (feature cells)");
    v("pv_down_sample", pv_down_sample, "image pixels per perspective feature cell");
    v("pv_z", pv_z, "model-frame height of the GT lines projected into the cameras (m)");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "bev_thickness", bev_thickness, 1);
    config::require_min(k / "pv_thickness", pv_thickness, 1);
    config::require_min(k / "pv_down_sample", pv_down_sample, 1);
  }
};

struct DataConfig {
  DatasetKind dataset = DatasetKind::kNuScenes;
  std::string root;  ///< dataset root directory
  std::string version = "v1.0-trainval";
  /// JSON of splits {split: [names]} (data/splits_file.h): nuScenes scene
  /// names, Argoverse 2 log ids; empty = built in (nuScenes) / every log
  /// of the split's directory (Argoverse 2).
  std::string splits_file;
  /// The scene lists the split names select: the built-in ones (splits_file
  /// empty), or the splits file's top level / its "geographic" object.
  SplitScheme split_scheme = SplitScheme::kOriginal;
  std::string train_split = "train";
  std::string val_split = "val";
  std::string cache_dir;  ///< `dtcl prepare` output; empty = <root>/.dtcl_cache
  /// nuScenes can_bus[7:16] source (CanBusSource); scenes without pose
  /// messages (blacklisted / no file) get zeros either way, as in MapTR.
  CanBusSource can_bus = CanBusSource::kAuto;
  /// The CAN-bus expansion folder (`<scene>_pose.json` files); empty =
  /// <root>/can_bus. MapTR's layout has it beside the root: ../can_bus.
  std::string can_bus_dir;
  /// Model-frame range [xmin, ymin, xmax, ymax] in metres.
  std::vector<double> pc_range{-15.0, -30.0, 15.0, 30.0};
  std::vector<std::string> classes{"divider", "ped_crossing", "boundary"};
  int num_points = 20;     ///< fixed points per GT instance
  int history_frames = 1;  ///< previous key frames per sample
  int batch_size = 1;
  int num_workers = 2;
  Av2Config av2;  ///< Argoverse 2 specifics
  // ---- cameras and image pipeline (data/pipeline) ----
  /// Camera channels in view order; empty = the dataset's default order
  /// (nuScenes: MapTR's 6 cameras).
  std::vector<std::string> cameras;
  double image_scale = 0.5;  ///< resize factor of every camera image
  int pad_divisor = 32;      ///< pad bottom/right to a multiple of this
  std::vector<double> img_mean{123.675, 116.28, 103.53};  ///< RGB, 0-255
  std::vector<double> img_std{58.395, 57.12, 57.375};     ///< RGB
  bool photometric_aug = true;                            ///< photometric distortion in training
  // ---- optional targets (cost: produced only when on) ----
  bool rasters = true;       ///< VPPSM instance / semantic BEV masks
  int bev_h = 200;           ///< raster rows (along y)
  int bev_w = 100;           ///< raster columns (along x)
  int raster_thickness = 3;  ///< polyline thickness in raster pixels
  bool depth = false;        ///< LiDAR depth maps for LSS depth supervision
  double depth_min = 1.0;    ///< metres, inclusive
  double depth_max = 35.0;   ///< metres, exclusive
  AuxSegDataConfig aux_seg;  ///< MapTRv2 auxiliary segmentation masks
  int max_orderings = 19;    ///< equivalent orderings per instance (padded)
  /// Drop samples with a missing camera, image or sweep (counted in a
  /// warning) instead of failing.
  bool skip_bad_samples = false;
  /// Training skips samples without ground truth, each replaced by the next
  /// sample that has some (MapTR's filter_empty_gt).
  bool filter_empty_gt = true;

  template <class V>
  void visit(V& v) {
    v("dataset", dataset, "nuscenes | av2");
    v("root", root, "dataset root directory");
    v("version", version, "table version folder, e.g. v1.0-trainval");
    v("splits_file", splits_file, "splits JSON {split: [scene names or AV2 log ids]}");
    v("split_scheme", split_scheme,
      "built-in splits: original | geographic (StreamMapNet's location-disjoint split)");
    v("train_split", train_split, "split used for training");
    v("val_split", val_split, "split used for evaluation");
    v("cache_dir", cache_dir, "prepare cache directory");
    v("can_bus", can_bus,
      "nuScenes can_bus[7:16] from the CAN-bus expansion: auto | none | required");
    v("can_bus_dir", can_bus_dir, "CAN-bus expansion folder (empty = <root>/can_bus)");
    v("pc_range", pc_range, "[xmin, ymin, xmax, ymax] metres");
    v("classes", classes, "map class names, in label order");
    v("num_points", num_points, "points per GT instance");
    v("history_frames", history_frames, "previous key frames per sample");
    v("batch_size", batch_size, "samples per batch per process");
    v("num_workers", num_workers, "threads decoding a batch's images and LiDAR sweeps (0 = 1)");
    v("av2", av2, "Argoverse 2 specifics");
    v("cameras", cameras, "camera channels in view order (empty = dataset default)");
    v("image_scale", image_scale, "resize factor of camera images");
    v("pad_divisor", pad_divisor, "pad images to a multiple of this");
    v("img_mean", img_mean, "normalisation mean (RGB, 0-255)");
    v("img_std", img_std, "normalisation std (RGB)");
    v("photometric_aug", photometric_aug, "photometric distortion in training");
    v("rasters", rasters, "produce VPPSM raster targets");
    v("bev_h", bev_h, "raster rows (y)");
    v("bev_w", bev_w, "raster columns (x)");
    v("raster_thickness", raster_thickness, "raster polyline thickness (pixels)");
    v("depth", depth, "produce LiDAR depth maps");
    v("depth_min", depth_min, "minimum depth (m)");
    v("depth_max", depth_max, "maximum depth (m, exclusive)");
    v("aux_seg", aux_seg, "MapTRv2 auxiliary segmentation targets");
    v("max_orderings", max_orderings, "equivalent orderings per GT instance");
    v("skip_bad_samples", skip_bad_samples, "skip samples with missing files");
    v("filter_empty_gt", filter_empty_gt, "training skips samples without ground truth");
  }

  void validate(const config::Key& k) const {
    config::require(can_bus != CanBusSource::kRequired || dataset == DatasetKind::kNuScenes,
                    k / "can_bus",
                    "'required' needs dataset nuscenes (the CAN-bus expansion is "
                    "nuScenes only), got dataset av2");
    config::require(split_scheme == SplitScheme::kOriginal || dataset == DatasetKind::kNuScenes ||
                        !splits_file.empty(),
                    k / "split_scheme",
                    "geographic on av2 reads data.splits_file's \"geographic\" object: "
                    "StreamMapNet's Argoverse 2 log lists (av2_train_split.txt / "
                    "av2_val_split.txt) are not shipped; convert them with "
                    "tools/av2_split_lists.py TRAIN_TXT VAL_TXT --out FILE and set "
                    "data.splits_file: FILE (data/splits/README.md)");
    config::require(pc_range.size() == 4, k / "pc_range",
                    "expected 4 values [xmin, ymin, xmax, ymax], got ", pc_range.size());
    config::require(pc_range[0] < pc_range[2] && pc_range[1] < pc_range[3], k / "pc_range",
                    "expected xmin < xmax and ymin < ymax");
    config::require(!classes.empty(), k / "classes", "needs at least one class");
    config::require_min(k / "num_points", num_points, 2);
    config::require_min(k / "history_frames", history_frames, 0);
    config::require_min(k / "batch_size", batch_size, 1);
    config::require_min(k / "num_workers", num_workers, 0);
    config::require(image_scale > 0.0 && image_scale <= 4.0, k / "image_scale",
                    "must be in (0, 4], got ", image_scale);
    config::require_min(k / "pad_divisor", pad_divisor, 1);
    config::require(img_mean.size() == 3, k / "img_mean", "expected 3 values, got ",
                    img_mean.size());
    config::require(img_std.size() == 3, k / "img_std", "expected 3 values, got ", img_std.size());
    for (double s : img_std) config::require(s > 0.0, k / "img_std", "must be > 0, got ", s);
    config::require(bev_h >= 1 && bev_w >= 1, k / "bev_h", "raster size must be >= 1");
    config::require_min(k / "raster_thickness", raster_thickness, 1);
    config::require(depth_min >= 0.0 && depth_min < depth_max, k / "depth_min",
                    "expected 0 <= depth_min < depth_max");
    config::require_min(k / "max_orderings", max_orderings, 2);
  }
};

}  // namespace dtcl::data
