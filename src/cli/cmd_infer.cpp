#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/device.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/dataset.h"
#include "data/loader/data_loader.h"
#include "train/experiment_config.h"
#include "train/inference.h"
#include "vis/bev_render.h"

namespace dtcl::cli {

int run_infer(const Args& args) {
  ArgParser p("infer", "Run a checkpoint on a dataset sample: results JSON and a BEV picture.");
  p.positional("CONFIG", "config file");
  p.positional("CKPT", "checkpoint");
  p.option("--sample", "TOKEN", "dataset sample token");
  p.option("--split", "NAME", "split holding the sample (default data.val_split)");
  p.option("--score-thr", "S", "score threshold of the picture", "0.3");
  p.option("--out", "DIR", "output directory", "infer_out");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  DTCL_CHECK(!p.get("--sample").empty(), ErrorKind::kUsage, "--sample", "a sample token is required");
  const auto rc = train::load_experiment(p.pos(0), p.all("--set"));
  const auto& cfg = rc.config;
  const std::string split = p.get("--split").empty() ? cfg.data.val_split : p.get("--split");
  auto ds = data::make_dataset(cfg.data, split);
  const std::string token = p.get("--sample");
  size_t index = ds->size();
  for (size_t i = 0; i < ds->size() && index == ds->size(); ++i) {
    if (ds->sample(i).current.token == token) index = i;
  }
  DTCL_CHECK(index < ds->size(), ErrorKind::kUsage, "--sample", "no sample '", token,
             "' in split ", split);
  const c10::Device device = parse_device(cfg.train.device);
  auto model = models::build_model(cfg.model, cfg.data);
  train::load_model_weights(p.pos(1), model);
  model->to(device);
  const data::Sample s = ds->sample(index);
  const data::Batch batch =
      train::batch_to(data::collate({s}, {index}, cfg.data, /*training=*/false, 0), device);
  torch::NoGradGuard ng;
  model->eval();
  const auto pred = train::forward_with_history(model, batch, nullptr);
  train::SplitPredictions sp;
  sp.tokens = {token};
  sp.preds = models::decode_predictions(pred, cfg.data.pc_range);
  sp.gts = {s.gt};
  const std::string out = p.get("--out");
  io::make_dirs(out);
  train::write_results_json(out + "/results.json", sp, cfg, rc.hash,
                            train::split_hash(ds->name(), sp.tokens), p.pos(1));
  vis::BevView view;
  view.x_min = cfg.data.pc_range[0];
  view.y_min = cfg.data.pc_range[1];
  view.x_max = cfg.data.pc_range[2];
  view.y_max = cfg.data.pc_range[3];
  const std::string pic = out + "/" + token + ".png";
  DTCL_CHECK(cv::imwrite(pic, vis::draw_pred_beside_gt(sp.preds[0], sp.gts[0], view,
                                                      p.get_double("--score-thr"))),
             ErrorKind::kIo, pic, "cannot write the picture");
  std::cout << "infer: " << sp.preds[0].size() << " vectors; results " << out
            << "/results.json; picture " << pic << "\n";
  return 0;
}

}  // namespace dtcl::cli
