#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/inference_flags.h"
#include "core/device.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/calib/calib_json.h"
#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "predict/predict.h"
#include "predict/raw_outputs.h"
#include "train/checkpoint.h"
#include "train/experiment_config.h"
#include "vis/sample_panel.h"

namespace dtcl::cli {
namespace {

// The dataset sample `token` of `split` (its index in *index).
data::Sample find_sample(const data::Dataset& ds, const std::string& token,
                         const std::string& split, size_t* index) {
  for (size_t i = 0; i < ds.size(); ++i) {
    data::Sample s = ds.sample(i);
    if (s.current.token == token) {
      *index = i;
      return s;
    }
  }
  DTCL_FAIL(ErrorKind::kUsage, "--sample", "no sample '", token, "' in split ", split);
}

}  // namespace

int run_infer(const Args& args) {
  ArgParser p("infer",
              "Run a checkpoint on a dataset sample or on raw camera images: results JSON and a "
              "picture.");
  p.positional("CONFIG", "config file");
  p.positional("CKPT", "checkpoint");
  p.option("--sample", "TOKEN", "dataset sample token");
  p.option("--split", "NAME", "split holding the sample (default data.val_split)");
  p.option("--write-calib", "FILE", "with --sample: also write the sample's calibration JSON");
  p.multi("--image", "PATH", "raw input: one image per camera, in data.cameras order (repeat)");
  p.option("--calib", "FILE", "raw input: calibration JSON (docs/demo.md describes it)");
  p.option("--score-thr", "S", "score threshold of the picture", "0.3");
  p.option("--out", "DIR", "output directory", "infer_out");
  p.option("--raw-out", "FILE",
           "also write the final decoder layer of every query before top-k as JSON: scores "
           "[Q][C] (sigmoid), pts [Q][P][2] metres");
  p.option("--raw-detail", "DIR",
           "also write neck features, BEV features and every decoder layer's outputs as .npy "
           "(with index.json)");
  add_inference_options(p);
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  const bool raw = p.has("--calib") || !p.all("--image").empty();
  DTCL_CHECK(raw != p.has("--sample"), ErrorKind::kUsage, "infer",
             "give either --sample TOKEN or --image PATH (per camera) with --calib FILE");
  DTCL_CHECK(!raw || p.has("--calib"), ErrorKind::kUsage, "--calib",
             "raw images need a calibration JSON");
  DTCL_CHECK(!p.has("--write-calib") || !raw, ErrorKind::kUsage, "--write-calib",
             "needs --sample TOKEN");
  const auto rc = train::load_experiment(p.pos(0), p.all("--set"));
  const auto& cfg = rc.config;

  data::Sample sample;
  size_t index = 0;
  std::string dataset_name = "raw";
  if (raw) {
    sample = data::single_frame_sample(
        data::read_calib_json(p.get("--calib"), p.all("--image"), cfg.data.cameras),
        cfg.data.history_frames);
  } else {
    const std::string split = p.get("--split").empty() ? cfg.data.val_split : p.get("--split");
    auto ds = data::make_dataset(cfg.data, split);
    dataset_name = ds->name();
    sample = find_sample(*ds, p.get("--sample"), split, &index);
    if (p.has("--write-calib")) data::write_calib_json(p.get("--write-calib"), sample.current);
  }

  const c10::Device device = parse_device(cfg.train.device);
  auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
  train::load_model_weights(p.pos(1), *model);
  model->to(device);
  models::prepare_inference(*model, read_inference_options(p), device);
  predict::SplitPredictions sp;
  models::MapPredictions raw_pred;
  data::FrameBatch raw_frame;
  predict::predict_samples(model, {sample}, {index}, cfg.data, device, sp, 50, &raw_pred,
                           &raw_frame);
  if (p.has("--raw-out")) {
    io::write_file_atomic(p.get("--raw-out"),
                          predict::raw_predictions_json(raw_pred, cfg.data.pc_range).dump() + "\n");
  }
  if (p.has("--raw-detail")) {
    predict::write_raw_detail(p.get("--raw-detail"), model, raw_frame, raw_pred, cfg.data.pc_range);
  }

  const std::string out = p.get("--out");
  io::make_dirs(out);
  const std::string& token = sp.tokens[0];
  predict::write_results_json(out + "/results.json", sp, cfg.data.classes, rc.hash,
                              predict::split_hash(dataset_name, sp.tokens), p.pos(1));
  const std::string pic = out + "/" + token + ".png";
  const cv::Mat img = vis::draw_sample_panel(
      sample.current, sp.preds[0], raw ? nullptr : &sp.gts[0],
      vis::BevView::from_range(cfg.data.pc_range), p.get_double("--score-thr"));
  DTCL_CHECK(cv::imwrite(pic, img), ErrorKind::kIo, pic, "cannot write the picture");
  std::cout << "infer: " << sp.preds[0].size() << " vectors; results " << out
            << "/results.json; picture " << pic << "\n";
  return 0;
}

}  // namespace dtcl::cli
