#include <opencv2/imgcodecs.hpp>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "eval/map_json.h"
#include "vis/bev_render.h"

namespace dtcl::cli {
namespace {

std::vector<std::string> split_classes(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void write_png(const std::string& path, const cv::Mat& img) {
  std::vector<uchar> buf;
  DTCL_CHECK(cv::imencode(".png", img, buf), ErrorKind::kIo, path, "cannot encode PNG");
  io::write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

}  // namespace

int run_vis(const Args& args) {
  ArgParser p("vis", "Draw predictions beside GT, camera projections, rasters, merged scene maps, videos.");
  p.positional("CONFIG", "config file (camera overlays and scene merging)", false);
  p.option("--results", "FILE", "results JSON to draw (MapTR format)");
  p.option("--gt", "FILE", "GT JSON to draw beside the predictions (optional)");
  p.option("--out", "DIR", "output directory", "vis_out");
  p.option("--score-thr", "S", "hide predictions below this score", "0.3");
  p.option("--sample", "TOKEN", "draw only this sample");
  p.option("--limit", "N", "draw at most N samples (0 = all)", "20");
  p.option("--video", "FILE", "also write the BEV pictures as a video (.mp4 or .avi)");
  p.option("--fps", "F", "video frame rate", "2");
  p.option("--classes", "A,B,..", "class names by label index", "divider,ped_crossing,boundary");
  p.option("--scene", "NAME", "scene to merge / render as a video (needs CONFIG)");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);

  if (p.num_pos() > 0 || p.has("--scene")) {
    std::cerr << "dtcl vis CONFIG: camera overlays and temporal scene merging need the dataset "
                 "reader's frames (poses, calibration), which this command does not load yet; "
                 "the library functions vis::draw_on_cameras and vis::merge_scene provide them. "
                 "Without CONFIG, `dtcl vis --results R [--gt G]` draws BEV pictures, rasters "
                 "and a video.\n";
    return 2;
  }
  DTCL_CHECK(p.has("--results"), ErrorKind::kUsage, "vis",
             "needs --results FILE; see dtcl vis --help");
  const std::vector<std::string> classes = split_classes(p.get("--classes"));
  const double thr = p.get_double("--score-thr");
  const int limit = p.get_int("--limit");
  eval::ResultsFile res = eval::read_results_file(p.get("--results"), classes);
  std::vector<std::vector<MapInstance>> gts(res.tokens.size());
  if (p.has("--gt")) {
    eval::GtFile gt = eval::read_gt_file(p.get("--gt"), classes);
    auto paired = eval::pair_by_token(gt, res);  // checks that the tokens agree
    res.tokens.clear();
    res.vectors.clear();
    gts.clear();
    for (eval::EvalSample& s : paired) {
      res.tokens.push_back(s.token);
      res.vectors.push_back(std::move(s.preds));
      gts.push_back(std::move(s.gts));
    }
  }
  const std::string out = p.get("--out");
  io::make_dirs(out);
  vis::BevView view;
  std::vector<cv::Mat> frames;
  int drawn = 0;
  for (size_t i = 0; i < res.tokens.size(); ++i) {
    if (p.has("--sample") && res.tokens[i] != p.get("--sample")) continue;
    if (limit > 0 && drawn >= limit) break;
    std::vector<MapInstance> g;
    for (const MapInstance& m : gts[i]) {
      if (m.label >= 0) g.push_back(m);
    }
    cv::Mat bev = vis::draw_pred_beside_gt(res.vectors[i], g, view, thr);
    write_png(out + "/vis_" + res.tokens[i] + "_bev.png", bev);
    std::vector<ScoredInstance> g_scored;
    for (const MapInstance& m : g) g_scored.push_back({m.label, 1.0, m.points});
    cv::Mat raster;
    cv::hconcat(vis::raster_picture(vis::rasterize(res.vectors[i], static_cast<int>(classes.size()),
                                                   view, thr)),
                vis::raster_picture(vis::rasterize(g_scored, static_cast<int>(classes.size()),
                                                   view, 0.0)),
                raster);
    write_png(out + "/vis_" + res.tokens[i] + "_raster.png", raster);
    if (p.has("--video")) frames.push_back(bev);
    ++drawn;
  }
  DTCL_CHECK(drawn > 0, ErrorKind::kUsage, p.has("--sample") ? "--sample" : "--results",
             "no sample to draw", p.has("--sample") ? " (token " + p.get("--sample") + " not found)" : "");
  if (p.has("--video")) vis::write_video(frames, p.get("--video"), p.get_double("--fps"));
  std::cout << "drew " << drawn << " sample(s) into " << out << "\n";
  return 0;
}

}  // namespace dtcl::cli
