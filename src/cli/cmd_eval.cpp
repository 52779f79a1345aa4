#include <array>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/inference_flags.h"
#include "cli/results_input.h"
#include "core/device.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "core/stopwatch.h"
#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "eval/chamfer_ap.h"
#include "eval/consistency/cmap.h"
#include "eval/consistency/cmap_input.h"
#include "eval/map_json.h"
#include "eval/synthetic_input.h"
#include "predict/consistency.h"
#include "predict/predict.h"
#include "predict/stream.h"
#include "train/checkpoint.h"
#include "train/experiment_config.h"

namespace dtcl::cli {
namespace {

std::vector<double> parse_thresholds(const ArgParser& p) {
  const std::string s = p.get("--thresholds");
  std::vector<double> out;
  for (const std::string& item : p.get_list("--thresholds")) {
    size_t pos = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &pos);
    } catch (...) {
      pos = 0;
    }
    DTCL_CHECK(pos == item.size() && pos > 0, ErrorKind::kUsage, "--thresholds",
               "expected comma-separated metres, got '", s, "'");
    out.push_back(v);
  }
  return out;
}

// C-mAP's options as the flags set them (MapTracker's constants otherwise).
eval::CmapOptions cmap_flag_options(const ArgParser& p) {
  eval::CmapOptions o;
  if (p.has("--threads")) o.num_threads = p.get_int("--threads");
  if (p.has("--score-thr")) o.score_threshold = p.get_double("--score-thr");
  return o;
}

// C-mAP options from the flags: the classes, MapTracker's constants, the
// canvas laid out for `range` (turns `samples` to MapTracker's axes).
eval::CmapOptions cmap_options(const ArgParser& p, const std::vector<std::string>& classes,
                               const std::array<double, 4>& range,
                               std::vector<eval::CmapSample>& samples) {
  eval::CmapOptions o = cmap_flag_options(p);
  o.class_names = classes;
  o.grid = eval::cmap_layout(range, samples);
  o.validate();
  return o;
}

// Writes a deterministic nuScenes-val-like GT / results pair (the benchmark
// input) to the two paths.
void write_synthetic(int num_samples, const std::string& gt_path, const std::string& res_path,
                     const std::vector<std::string>& classes) {
  eval::SyntheticEvalSpec spec;
  spec.num_samples = num_samples;
  const auto samples = eval::make_synthetic_eval_input(spec);
  eval::GtFile gt;
  eval::ResultsFile res;
  res.meta = eval::make_results_meta("", "", "synthetic");
  for (const eval::EvalSample& s : samples) {
    gt.tokens.push_back(s.token);
    gt.vectors.push_back(s.gts);
    res.tokens.push_back(s.token);
    res.vectors.push_back(s.preds);
  }
  eval::write_gt_file(gt_path, gt, classes);
  eval::write_results_file(res_path, res, classes);
  log::info("wrote ", num_samples, " synthetic samples to ", gt_path, " and ", res_path);
}

// `dtcl eval CONFIG CKPT`: the checkpoint's predictions on the config's
// val split (data.val_split, or --split), scored with the config's
// thresholds (or --thresholds); --write-results keeps the
// MapTR results JSON.
int eval_checkpoint(const ArgParser& p) {
  const auto rc = train::load_experiment(p.pos(0), p.all("--set"));
  const auto& cfg = rc.config;
  const std::string split = p.get("--split").empty() ? cfg.data.val_split : p.get("--split");
  const c10::Device device = parse_device(cfg.train.device);
  auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
  const train::CheckpointMeta meta = train::load_model_weights(p.pos(1), *model);
  if (!meta.config_hash.empty() && meta.config_hash != rc.hash) {
    log::warn("checkpoint config hash ", meta.config_hash, " differs from the config's ", rc.hash);
  }
  model->to(device);
  models::prepare_inference(*model, read_inference_options(p), device);
  auto ds = data::make_dataset(cfg.data, split);
  // C-mAP measures the model as it runs on a drive: streamed.
  const bool streaming = p.has("--streaming") || p.has("--consistency");
  const predict::SplitPredictions pred = streaming
                                             ? predict::predict_stream(model, *ds, cfg.data, device)
                                             : predict::predict_split(model, *ds, cfg.data, device);
  eval::EvalOptions opt = predict::eval_options(cfg.data, cfg.eval);
  if (p.has("--thresholds")) opt.thresholds = parse_thresholds(p);
  if (p.has("--threads")) opt.num_threads = p.get_int("--threads");
  opt.validate();
  std::vector<eval::EvalSample> samples(pred.tokens.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    samples[i] = {pred.tokens[i], pred.gts[i], pred.preds[i]};
  }
  const eval::EvalResult r = eval::evaluate(samples, opt);
  std::cout << eval::format_table(r);
  std::cout << "split " << split << ": " << pred.tokens.size() << " samples"
            << (streaming ? " streamed scene by scene" : "") << ", " << pred.fps()
            << " FPS (forward + decode, " << device.str() << ")\n";
  nlohmann::json consistency;
  if (p.has("--consistency")) {
    const predict::ConsistencyScore c =
        predict::evaluate_consistency(pred, cfg.data, cmap_flag_options(p));
    std::cout << eval::format_cmap_table(c.result) << eval::format_map_beside_cmap(r, c.result);
    consistency = eval::cmap_to_json(c.result, c.options);
  }
  const std::string ds_hash = predict::split_hash(ds->name(), pred.tokens);
  if (p.has("--write-results")) {
    predict::write_results_json(p.get("--write-results"), pred, cfg.data.classes, rc.hash, ds_hash,
                                p.pos(1));
    log::info("results written to ", p.get("--write-results"));
  }
  if (p.has("--out")) {
    nlohmann::json m = eval::metrics_to_json(r, opt);
    m["checkpoint"] = p.pos(1);
    m["config_hash"] = rc.hash;
    m["dataset_hash"] = ds_hash;
    m["split"] = split;
    m["fps"] = pred.fps();
    m["streaming"] = streaming;
    if (!consistency.is_null()) m["consistency"] = consistency;
    io::write_file_atomic(p.get("--out"), m.dump(2) + "\n");
    log::info("metrics written to ", p.get("--out"));
  }
  return 0;
}

}  // namespace

int run_eval(const Args& args) {
  ArgParser p("eval", "Chamfer-AP evaluation: of a results file against GT, or of a checkpoint.");
  p.positional("CONFIG", "config file (with CKPT)", false);
  p.positional("CKPT", "checkpoint to run on the configured split", false);
  p.option("--split", "NAME", "CONFIG CKPT: split to evaluate (default data.val_split)");
  p.option("--write-results", "FILE", "CONFIG CKPT: also write the MapTR results JSON");
  add_results_options(p, "ground-truth JSON (MapTR format, from `dtcl gt`)");
  p.option("--out", "FILE", "write metrics JSON here");
  p.option("--thresholds", "T1,T2,..", "Chamfer thresholds in metres (default: --preset)");
  p.option("--preset", "NAME", "threshold preset: maptr (0.5,1,1.5) or smn-100x50 (1,1.5,2)",
           "maptr");
  p.flag("--maptrv2", "use 100-point predictions as given (MapTRv2 behaviour)");
  p.flag("--consistency",
         "also compute MapTracker's consistency-aware mAP (C-mAP; the GT or results file must "
         "carry each sample's scene_token and model2global pose); CONFIG CKPT: the split is "
         "streamed (implies --streaming)");
  p.flag("--streaming",
         "CONFIG CKPT: predict scene by scene, frames in timestamp order, one frame per forward; "
         "a temporal-fusion model gets its previous BEV from its own previous frame (reset at "
         "each scene start) instead of history frames recomputed per sample");
  p.option(
      "--score-thr", "S",
      "--consistency: score threshold of the predictions linked into tracks (MapTracker: 0.4)");
  p.option("--synthetic", "N",
           "first write a deterministic nuScenes-like GT/results pair of N samples to "
           "--gt/--results (the benchmark input)");
  add_inference_options(p);
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);

  if (p.num_pos() > 0) {
    DTCL_CHECK(!p.has("--results") && !p.has("--gt"), ErrorKind::kUsage, "eval",
               "give either CONFIG CKPT or --results/--gt, not both");
    DTCL_CHECK(p.num_pos() == 2, ErrorKind::kUsage, "CKPT", "CONFIG CKPT needs a checkpoint");
    return eval_checkpoint(p);
  }
  DTCL_CHECK(p.has("--results") && p.has("--gt"), ErrorKind::kUsage, "eval",
             "needs --results FILE and --gt FILE (or CONFIG CKPT); see dtcl eval --help");

  eval::EvalOptions opt;
  opt.class_names = results_classes(p);
  opt.thresholds =
      p.has("--thresholds") ? parse_thresholds(p) : eval::threshold_preset(p.get("--preset"));
  opt.keep_presampled_predictions = p.has("--maptrv2");
  if (p.has("--threads")) opt.num_threads = p.get_int("--threads");
  opt.validate();

  if (p.has("--synthetic")) {
    const int n = p.get_int("--synthetic");
    DTCL_CHECK(n > 0, ErrorKind::kUsage, "--synthetic", "expected a positive count, got ", n);
    write_synthetic(n, p.get("--gt"), p.get("--results"), opt.class_names);
  }

  const Stopwatch read_time;
  std::vector<eval::EvalSample> samples;
  std::vector<eval::CmapSample> cmap_samples;
  if (p.has("--consistency")) {
    ResultsFiles f = read_results_files(p);
    samples = eval::pair_by_token(f.gt, f.results);
    cmap_samples = eval::pair_for_cmap(std::move(f.gt), std::move(f.results), p.get("--gt"),
                                       p.get("--results"));
  } else {
    samples = read_results_input(p, /*gt_required=*/true);
  }
  const double read_s = read_time.seconds();
  const eval::EvalResult r = eval::evaluate(samples, opt);
  std::cout << eval::format_table(r);
  std::cout << "read " << read_s << " s, evaluate " << r.seconds << " s; " << r.counters.pairs_exact
            << " exact Chamfer pairs of " << r.counters.pairs << ", " << r.counters.gate_geos
            << " GEOS gate decisions\n";
  nlohmann::json consistency;
  if (p.has("--consistency")) {
    const eval::CmapOptions co = cmap_options(p, opt.class_names, results_range(p), cmap_samples);
    const eval::CmapResult cr = eval::evaluate_cmap(cmap_samples, co);
    std::cout << eval::format_cmap_table(cr) << eval::format_map_beside_cmap(r, cr);
    consistency = eval::cmap_to_json(cr, co);
  }
  if (r.counters.ignored_labels > 0) {
    log::warn(r.counters.ignored_labels,
              " vectors have a class outside --classes and were ignored");
  }
  if (p.has("--out")) {
    nlohmann::json m = eval::metrics_to_json(r, opt);
    m["results"] = p.get("--results");
    m["gt"] = p.get("--gt");
    m["read_seconds"] = read_s;
    if (!consistency.is_null()) m["consistency"] = consistency;
    io::write_file_atomic(p.get("--out"), m.dump(2) + "\n");
    log::info("metrics written to ", p.get("--out"));
  }
  return 0;
}

}  // namespace dtcl::cli
