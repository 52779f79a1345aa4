#include "train/method_rules.h"

#include <algorithm>
#include <cmath>

#include "core/geometry/range2d.h"
#include "train/experiment_config.h"

namespace dtcl::train {
namespace {

using config::require;
using models::TemporalFusionKind;
using models::ViewTransformerKind;

bool close_to(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b)); }

void check_depth(const ExperimentConfig& c, const config::Key& k) {
  const auto& d = c.loss.depth;
  if (!d.enabled) return;
  const config::Key key = k / "loss" / "depth" / "enabled";
  require(c.model.view_transformer.kind == ViewTransformerKind::kLss, key,
          "the depth loss needs the LSS depth output: set model.view_transformer.kind: lss "
          "or loss.depth.enabled: false");
  require(c.data.depth, key, "the depth loss needs LiDAR depth targets: set data.depth: true");
  const auto& db = c.model.view_transformer.lss.dbound;
  const long model_bins = std::lround((db[1] - db[0]) / db[2]);
  const long loss_bins = std::lround((d.dmax - d.dmin) / d.step);
  require(close_to(d.dmin, db[0]) && close_to(d.step, db[2]) && model_bins == loss_bins,
          k / "loss" / "depth", "bins [dmin ", d.dmin, ", dmax ", d.dmax, ", step ", d.step,
          "] must equal model.view_transformer.lss.dbound [", db[0], ", ", db[1], ", ", db[2], "]");
}

void check_vppsm(const ExperimentConfig& c, const config::Key& k) {
  if (!c.loss.vppsm.enabled) return;
  const config::Key key = k / "loss" / "vppsm" / "enabled";
  require(c.model.vppsm.enabled, key,
          "the VPPSM losses need model.vppsm.enabled: true (or set loss.vppsm.enabled: false)");
  require(c.data.rasters, key, "the VPPSM losses need raster targets: set data.rasters: true");
  const auto need = c.data.classes.size() + 1;
  require(c.loss.vppsm.seg_class_weights.size() == need, k / "loss" / "vppsm" / "seg_class_weights",
          "expected ", need, " weights (background first), got ",
          c.loss.vppsm.seg_class_weights.size());
}

// MapTRv2's auxiliary segmentation: a head, its targets and its loss come
// together (a head no loss reaches would be untrained parameters).
void check_aux_seg(const ExperimentConfig& c, const config::Key& k) {
  const auto& m = c.model.aux_seg;
  const auto& d = c.data.aux_seg;
  struct Part {
    bool loss, head, data;
    const char *loss_key, *head_key, *data_key;
  };
  const Part parts[] = {
      {c.loss.seg.enabled, m.bev, d.bev, "seg", "bev", "bev"},
      {c.loss.pv_seg.enabled, m.pv, d.pv, "pv_seg", "pv", "pv"},
  };
  for (const Part& p : parts) {
    const config::Key loss_key = k / "loss" / p.loss_key / "enabled";
    if (p.loss) {
      require(p.head, loss_key, "needs its head: set model.aux_seg.", p.head_key, ": true");
      require(p.data, loss_key, "needs its masks: set data.aux_seg.", p.data_key, ": true");
    } else {
      require(!p.head, k / "model" / "aux_seg" / p.head_key, "the head trains only through loss.",
              p.loss_key, ", which is off: set loss.", p.loss_key,
              ".enabled: true or model.aux_seg.", p.head_key, ": false");
    }
  }
  if (m.bev || m.pv) {
    const auto n = static_cast<int>(c.data.classes.size());
    require(m.classes == 1 || m.classes == n, k / "model" / "aux_seg" / "classes",
            "expected 1 (any map element) or ", n, " (one per data.classes), got ", m.classes);
  }
  if (c.loss.pv_seg.enabled) {
    // The last FPN level: backbone stage s has stride 4 · 2^s, every extra
    // FPN level (stride-2 max-pool) doubles it.
    const auto& oi = c.model.backbone.out_indices;
    const int extra = c.model.fpn_out_levels - static_cast<int>(oi.size());
    const int stride = (4 << oi.back()) << std::max(0, extra);
    require(d.pv_down_sample == stride, k / "data" / "aux_seg" / "pv_down_sample",
            "must equal the stride of the last FPN level (", stride, " px), got ",
            d.pv_down_sample);
  }
}

void check_aifcl(const ExperimentConfig& c, const config::Key& k) {
  const config::Key key = k / "loss" / "aifcl" / "enabled";
  if (c.loss.aifcl.enabled) {
    require(c.model.contrastive_dims > 0, key,
            "AIFCL needs the contrastive head: set model.contrastive_dims > 0");
    require(c.data.history_frames >= 1, key,
            "AIFCL contrasts with history frames: set data.history_frames >= 1");
  } else {
    require(c.model.contrastive_dims == 0, k / "model" / "contrastive_dims",
            "the contrastive head trains only through AIFCL, which is off: set "
            "model.contrastive_dims: 0 or loss.aifcl.enabled: true");
  }
}

void check_mcl(const ExperimentConfig& c, const config::Key& k) {
  const auto& m = c.loss.mcl;
  if (!m.enabled) return;
  require(c.data.history_frames >= 1, k / "loss" / "mcl" / "enabled",
          "MCL compares with history frames: set data.history_frames >= 1");
  const Range2d range = Range2d::from_pc_range(c.data.pc_range);
  const double h = range.height() / m.resolution, w = range.width() / m.resolution;
  require(close_to(m.canvas[0], h) && close_to(m.canvas[1], w), k / "loss" / "mcl" / "canvas",
          "expected [", h, ", ", w, "] to cover data.pc_range at ", m.resolution, " m, got [",
          m.canvas[0], ", ", m.canvas[1], "]");
}

void check_one2many(const ExperimentConfig& c, const config::Key& k) {
  if (c.loss.one2many.enabled) {
    require(c.model.hybrid.num_queries > 0, k / "loss" / "one2many" / "enabled",
            "the one-to-many loss needs hybrid queries: set model.hybrid.num_queries > 0");
  } else {
    require(c.model.hybrid.num_queries == 0, k / "model" / "hybrid" / "num_queries",
            "hybrid queries train only through the one-to-many loss, which is off: set "
            "model.hybrid.num_queries: 0 or loss.one2many.enabled: true");
  }
}

void check_history(const ExperimentConfig& c, const config::Key& k) {
  require(c.data.history_frames == 0 || training_uses_history(c), k / "data" / "history_frames",
          "is ", c.data.history_frames,
          " but nothing consumes history frames (loss.aifcl, loss.mcl and model.fusion.kind "
          "are off): set data.history_frames: 0");
}

}  // namespace

bool training_uses_history(const ExperimentConfig& c) {
  return losses_read_history(c) || inference_uses_history(c);
}

bool losses_read_history(const ExperimentConfig& c) {
  return c.loss.aifcl.enabled || c.loss.mcl.enabled;
}

bool inference_uses_history(const ExperimentConfig& c) {
  return c.model.fusion.kind != TemporalFusionKind::kNone;
}

void check_method_rules(const ExperimentConfig& c, const config::Key& k) {
  check_depth(c, k);
  check_vppsm(c, k);
  check_aux_seg(c, k);
  check_aifcl(c, k);
  check_mcl(c, k);
  check_one2many(c, k);
  check_history(c, k);
  const auto& lw = c.loss.layer_weights;
  require(lw.empty() || static_cast<int>(lw.size()) == c.model.num_decoder_layers,
          k / "loss" / "layer_weights", "expected ", c.model.num_decoder_layers,
          " weights (one per decoder layer, model.num_decoder_layers), got ", lw.size());
}

// Defined here, beside the rules it runs: the config is one struct, its
// cross-section rules one concept, and experiment_config.cpp (loading,
// writing) does not include this file.
void ExperimentConfig::validate(const config::Key& k) const {
  config::require(static_cast<int>(data.classes.size()) >= 1, k / "data" / "classes",
                  "needs at least one class");
  check_method_rules(*this, k);
}

}  // namespace dtcl::train
