// The few facts about a dataset config that a model is built for: the
// model-frame range, the class count, the BEV grid and the camera count.
// Keeps the models layer independent of the data config.
//
//   auto net = models::build_model(cfg.model, data::model_data_spec(cfg.data));
#pragma once

#include <cstdint>
#include <vector>

namespace dtcl::data {

struct DataConfig;

struct ModelDataSpec {
  /// Model-frame range [xmin, ymin, xmax, ymax] metres (data.pc_range).
  std::vector<double> pc_range{-15.0, -30.0, 15.0, 30.0};
  /// Map classes (data.classes.size()).
  int64_t num_classes = 3;
  /// BEV grid rows (↔ y) and columns (↔ x) (data.bev_h, data.bev_w).
  int64_t bev_h = 200;
  int64_t bev_w = 100;
  /// Cameras per frame (data::num_cameras).
  int64_t num_cams = 6;
};

/// The spec of `data`: its range, class count, grid, and cameras (the list's
/// size, or the dataset's rig when the list is empty).
ModelDataSpec model_data_spec(const DataConfig& data);

}  // namespace dtcl::data
