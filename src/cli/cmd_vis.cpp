#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <iostream>
#include <map>
#include <memory>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/results_input.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "train/experiment_config.h"
#include "vis/bev_render.h"
#include "vis/camera_overlay.h"
#include "vis/sample_panel.h"

namespace dtcl::cli {
namespace {

void write_png(const std::string& path, const cv::Mat& img) {
  std::vector<uchar> buf;
  DTCL_CHECK(cv::imencode(".png", img, buf), ErrorKind::kIo, path, "cannot encode PNG");
  io::write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

std::vector<ScoredInstance> as_scored(const std::vector<MapInstance>& gts) {
  std::vector<ScoredInstance> out;
  for (const MapInstance& m : gts) out.push_back({m.label, 1.0, m.points});
  return out;
}

// Two pictures side by side, the lower one padded with white at the bottom.
cv::Mat beside(const cv::Mat& a, const cv::Mat& b) {
  const int h = std::max(a.rows, b.rows);
  cv::Mat pa, pb, out;
  cv::copyMakeBorder(a, pa, 0, h - a.rows, 0, 4, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
  cv::copyMakeBorder(b, pb, 0, h - b.rows, 0, 0, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
  cv::hconcat(pa, pb, out);
  return out;
}

// What is drawn for one sample.
struct VisItem {
  const eval::EvalSample* result = nullptr;  // predictions (and --gt GT)
  std::unique_ptr<data::Sample> sample;      // dataset sample (with CONFIG)
  bool has_file_gt = false;                  // GT from --gt, not the dataset
  // The GT to draw: classes outside --classes (label -1) left out.
  std::vector<MapInstance> gts() const {
    const std::vector<MapInstance>& all = sample && !has_file_gt ? sample->gt : result->gts;
    std::vector<MapInstance> out;
    for (const MapInstance& m : all) {
      if (m.label >= 0) out.push_back(m);
    }
    return out;
  }
};

class Drawer {
 public:
  Drawer(const ArgParser& p, vis::BevView view, int num_classes)
      : out_(p.get("--out")),
        thr_(p.get_double("--score-thr")),
        view_(view),
        num_classes_(num_classes),
        camera_width_(p.get_int("--camera-width")) {
    DTCL_CHECK(camera_width_ > 0, ErrorKind::kUsage, "--camera-width",
               "expected a positive pixel count, got ", camera_width_);
  }

  // The per-sample pictures: BEV prediction beside GT, the raster grids and,
  // with a dataset sample, the camera overlay. Returns the video frame
  // when `want_frame` (else an empty picture).
  cv::Mat draw(const VisItem& it, bool want_frame) const {
    const std::string& token = it.result->token;
    const std::vector<MapInstance> gts = it.gts();
    const cv::Mat bev = vis::draw_pred_beside_gt(it.result->preds, gts, view_, thr_);
    write_png(out_ + "/vis_" + token + "_bev.png", bev);
    write_png(
        out_ + "/vis_" + token + "_raster.png",
        beside(vis::raster_picture(vis::rasterize(it.result->preds, num_classes_, view_, thr_)),
               vis::raster_picture(vis::rasterize(as_scored(gts), num_classes_, view_, 0.0))));
    if (!it.sample) return want_frame ? bev : cv::Mat();
    const data::FrameInfo& f = it.sample->current;
    write_png(
        out_ + "/vis_" + token + "_cameras.png",
        vis::draw_on_cameras(f, it.result->preds, vis::ground_height(f), thr_, camera_width_));
    return want_frame ? vis::draw_sample_panel(f, it.result->preds, &gts, view_, thr_) : cv::Mat();
  }

  // The scene's per-frame maps merged through the ego poses: predictions
  // (left) beside GT (right).
  void merge(const std::vector<VisItem>& items, const std::string& scene) const {
    std::vector<vis::SceneFrame> pred, gt;
    for (const VisItem& it : items) {
      const data::FrameInfo& f = it.sample->current;
      const Pose3 model2global = f.ego2global * f.model2ego;
      pred.push_back({model2global, it.result->preds});
      gt.push_back({model2global, as_scored(it.gts())});
    }
    const double px_per_m = 4.0;
    write_png(out_ + "/scene_" + scene + "_merged.png",
              beside(vis::merge_scene(pred, px_per_m, thr_), vis::merge_scene(gt, px_per_m, 0.0)));
  }

 private:
  std::string out_;
  double thr_;
  vis::BevView view_;
  int num_classes_;
  int camera_width_;
};

void declare_vis_options(ArgParser& p) {
  p.positional("CONFIG", "config file: dataset samples for camera overlays and scene merging",
               false);
  add_results_options(
      p, "GT JSON to draw beside the predictions (default with CONFIG: the dataset's)");
  p.option("--split", "NAME", "with CONFIG: split holding the samples (default data.val_split)");
  p.option("--out", "DIR", "output directory", "vis_out");
  p.option("--score-thr", "S", "hide predictions below this score", "0.3");
  p.option("--sample", "TOKEN", "draw only this sample");
  p.option("--limit", "N", "draw at most N samples (0 = all; a --scene is drawn whole)", "20");
  p.option("--scene", "NAME", "with CONFIG: draw this scene's frames and merge them into one map");
  p.option("--camera-width", "PX", "with CONFIG: width of each camera tile", "480");
  p.option("--video", "FILE", "also write the drawn frames as a video (.mp4 or .avi)");
  p.option("--fps", "F", "video frame rate", "2");
  p.common_config_options();
}

}  // namespace

int run_vis(const Args& args) {
  ArgParser p(
      "vis", "Draw predictions beside GT, camera projections, rasters, merged scene maps, videos.");
  declare_vis_options(p);
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  DTCL_CHECK(!p.has("--scene") || p.num_pos() > 0, ErrorKind::kUsage, "--scene",
             "needs CONFIG (the dataset's ego poses)");
  DTCL_CHECK(!p.has("--scene") || !p.has("--sample"), ErrorKind::kUsage, "--scene",
             "give --scene or --sample, not both");
  const std::vector<eval::EvalSample> results = read_results_input(p, /*gt_required=*/false);
  const int limit = p.has("--scene") ? 0 : p.get_int("--limit");
  auto wanted = [&](const std::string& token) {
    return !p.has("--sample") || token == p.get("--sample");
  };

  std::vector<VisItem> items;
  vis::BevView view;
  int num_classes = static_cast<int>(results_classes(p).size());
  if (p.num_pos() > 0) {
    const auto cfg = train::load_experiment(p.pos(0), p.all("--set")).config;
    view = vis::BevView::from_range(cfg.data.pc_range);
    num_classes = static_cast<int>(cfg.data.classes.size());
    const std::string split = p.get("--split").empty() ? cfg.data.val_split : p.get("--split");
    const auto ds = data::make_dataset(cfg.data, split);
    std::map<std::string, const eval::EvalSample*> by_token;
    for (const eval::EvalSample& r : results) by_token[r.token] = &r;
    for (size_t i = 0; i < ds->size() && (limit <= 0 || static_cast<int>(items.size()) < limit);
         ++i) {
      auto s = std::make_unique<data::Sample>(ds->sample(i));
      const auto r = by_token.find(s->current.token);
      if (r == by_token.end() || !wanted(s->current.token)) continue;
      if (p.has("--scene") && s->current.scene != p.get("--scene")) continue;
      VisItem it;
      it.result = r->second;
      it.sample = std::move(s);
      it.has_file_gt = p.has("--gt");
      items.push_back(std::move(it));
    }
    // The merged map's trajectory and the video follow the scene in time.
    if (p.has("--scene")) {
      std::stable_sort(items.begin(), items.end(), [](const VisItem& a, const VisItem& b) {
        return a.sample->current.frame_index < b.sample->current.frame_index;
      });
    }
    DTCL_CHECK(!items.empty() || p.has("--sample"), ErrorKind::kData, p.get("--results"),
               "no results token is a sample of ", ds->name(),
               p.has("--scene") ? " in scene " + p.get("--scene") : std::string());
  } else {
    for (const eval::EvalSample& r : results) {
      if (limit > 0 && static_cast<int>(items.size()) >= limit) break;
      if (!wanted(r.token)) continue;
      VisItem it;
      it.result = &r;
      items.push_back(std::move(it));
    }
  }
  DTCL_CHECK(!items.empty(), ErrorKind::kUsage, p.has("--sample") ? "--sample" : "--results",
             "no sample to draw",
             p.has("--sample") ? " (token " + p.get("--sample") + " not found)" : "");

  const std::string out = p.get("--out");
  io::make_dirs(out);
  const Drawer drawer(p, view, num_classes);
  std::vector<cv::Mat> frames;
  for (const VisItem& it : items) {
    cv::Mat frame = drawer.draw(it, p.has("--video"));
    if (!frame.empty()) frames.push_back(std::move(frame));
  }
  if (p.has("--scene")) drawer.merge(items, p.get("--scene"));
  if (p.has("--video")) vis::write_video(frames, p.get("--video"), p.get_double("--fps"));
  std::cout << "drew " << items.size() << " sample(s) into " << out;
  if (p.has("--scene"))
    std::cout << "; merged map " << out << "/scene_" << p.get("--scene") << "_merged.png";
  if (p.has("--video")) std::cout << "; video " << p.get("--video");
  std::cout << "\n";
  return 0;
}

}  // namespace dtcl::cli
