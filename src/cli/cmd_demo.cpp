// `dtcl demo`: the built-in synthetic world synthesised if absent, the
// untrained model scored, the config's fixed schedule trained (the time
// budget is only a safety stop that says when it fired), the final weights
// scored, pictures, one val scene merged into a map and a video drawn, and a
// summary a person reads (docs/demo.md).

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/prepare_splits.h"
#include "cli/repository_root.h"
#include "core/device.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/progress.h"
#include "core/stopwatch.h"
#include "data/dataset_factory.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "eval/consistency/cmap_input.h"
#include "eval/map_json.h"
#include "predict/consistency.h"
#include "predict/predict.h"
#include "predict/stream.h"
#include "synth/synth_dataset.h"
#include "train/checkpoint.h"
#include "train/map_task.h"
#include "train/run_training.h"
#include "vis/bev_render.h"

namespace dtcl::cli {
namespace {

namespace fs = std::filesystem;

// Where the demo reads and writes.
struct DemoPaths {
  std::string data;      // the synthetic dataset (DIR/config.yaml)
  std::string work;      // the training work directory
  std::string pictures;  // prediction beside GT, one PNG per val sample
  std::string scene;     // one val scene: per-frame pictures, merged map, video
  std::string results() const { return work + "/results.json"; }
  std::string metrics() const { return work + "/metrics.json"; }
};

// A split's predictions and their Chamfer-AP; for the trained model also
// the C-mAP of the split streamed.
struct Scored {
  predict::SplitPredictions pred;
  eval::EvalResult eval;
  std::optional<predict::ConsistencyScore> consistency;
};

// Step 1: synthesises the dataset into `dir` (seed 0) unless it holds a
// config.yaml.
void ensure_dataset(const std::string& dir, int scenes) {
  if (fs::exists(dir + "/config.yaml")) {
    // A world synthesised earlier with another scene count (an older
    // demo's default, or another --scenes) would silently give another
    // number: it is used only when asked for by its size.
    const std::string splits = dir + "/splits.json";
    if (fs::exists(splits)) {
      const auto n = data::nusc::split_scenes(splits, "train", "").size() +
                     data::nusc::split_scenes(splits, "val", "").size();
      DTCL_CHECK(static_cast<int>(n) == scenes, ErrorKind::kUsage, dir, "holds a world of ", n,
                 " scenes, the demo asks for ", scenes, " (--scenes): pass --scenes ", n,
                 " to train on it, or another --data "
                 "directory (or remove this one) to synthesise ",
                 scenes, " scenes");
    }
    std::cout << "demo: using the dataset in " << dir << std::endl;
    return;
  }
  synth::SynthOptions so;
  so.out = dir;
  so.scenes = scenes;
  so.seed = 0;
  const std::string repo = repository_root();
  DTCL_CHECK(!repo.empty(), ErrorKind::kUsage, "--data",
             "cannot find the repository's configs/ directory to synthesise the dataset");
  so.base_config = repo + "/configs/dtcl_tiny_synth.yaml";
  std::cout << "demo: synthesising " << so.scenes << " scenes into " << dir << std::endl;
  const auto st = synth::generate_dataset(so);
  std::cout << "demo: " << st.frames << " frames (train " << st.train_scenes << " / val "
            << st.val_scenes << " scenes) in " << st.seconds << " s" << std::endl;
}

Scored score(models::DTCLMapper& model, const data::Dataset& val,
             const train::ExperimentConfig& cfg, const c10::Device& device) {
  Scored s;
  s.pred = predict::predict_split(model, val, cfg.data, device);
  s.eval = predict::evaluate_predictions(s.pred, cfg.data, cfg.eval);
  return s;
}

// Step 2: the untrained model, initialised as training initialises it
// (run_training seeds with cfg.seed right before building the model).
Scored score_untrained(const data::Dataset& val, const train::ExperimentConfig& cfg,
                       const c10::Device& device) {
  torch::manual_seed(static_cast<uint64_t>(cfg.seed));
  auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
  model->to(device);
  Scored s = score(model, val, cfg, device);
  std::cout << "demo: untrained mAP " << s.eval.map << " on " << s.pred.tokens.size()
            << " val samples" << std::endl;
  return s;
}

// Step 3: the config's schedule; a previous demo run in the work directory
// resumes (a finished one is only scored again).
train::TrainResult train_schedule(const train::ResolvedConfig& rc, const DemoPaths& paths) {
  train::RunOptions ro;
  ro.work_dir = paths.work;
  ro.resume = train::ResumeFrom::latest();
  ro.command_line = "dtcl demo";
  train::MapTaskOptions mo;
  mo.results_dir = paths.work + "/results";
  mo.config_hash = rc.hash;
  return train::run_training(rc, ro, train::map_task_factory(mo));
}

// True when the run ended on train.time_budget_minutes: neither the end of
// the schedule, nor a signal, nor train.max_iters.
bool stopped_by_budget(const train::TrainResult& tr, const train::TrainConfig& tc) {
  const bool by_iters = tc.max_iters > 0 && tr.end_iter >= tc.max_iters;
  return !tr.completed && !tr.interrupted && !by_iters;
}

// C-mAP (MapTracker's protocol) of the model on `val` streamed scene by
// scene, as it runs on a drive (predict/stream.h).
predict::ConsistencyScore score_consistency(models::DTCLMapper& model, const data::Dataset& val,
                                            const train::ExperimentConfig& cfg,
                                            const c10::Device& device) {
  const predict::SplitPredictions streamed = predict::predict_stream(model, val, cfg.data, device);
  return predict::evaluate_consistency(streamed, cfg.data);
}

// Step 4: the final weights (the run's last checkpoint) on the val split;
// writes the MapTR results JSON and the metrics JSON.
Scored score_trained(const train::ResolvedConfig& rc, const train::TrainResult& tr,
                     const data::Dataset& val, const c10::Device& device, const Scored& untrained,
                     const DemoPaths& paths) {
  const auto& cfg = rc.config;
  const std::string& ckpt = tr.last_checkpoint;
  DTCL_CHECK(!ckpt.empty() && fs::exists(ckpt), ErrorKind::kRuntime, paths.work,
             "training wrote no checkpoint to evaluate");
  auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
  train::load_model_weights(ckpt, *model);
  model->to(device);
  Scored s = score(model, val, cfg, device);
  s.consistency = score_consistency(model, val, cfg, device);
  predict::write_results_json(paths.results(), s.pred, cfg.data.classes, rc.hash,
                              predict::split_hash(val.name(), s.pred.tokens), ckpt);
  nlohmann::json metrics = eval::metrics_to_json(s.eval, predict::eval_options(cfg.data, cfg.eval));
  metrics["untrained_mAP"] = untrained.eval.map;
  metrics["fps"] = s.pred.fps();
  metrics["train_steps"] = std::max(tr.end_iter, tr.start_iter);
  metrics["schedule_steps"] = tr.total_iters;
  metrics["stopped_by_time_budget"] = stopped_by_budget(tr, cfg.train);
  metrics["train_seconds"] = tr.wall_seconds;
  metrics["checkpoint"] = ckpt;
  metrics["consistency"] = eval::cmap_to_json(s.consistency->result, s.consistency->options);
  metrics["consistency"]["streamed"] = true;
  io::write_file_atomic(paths.metrics(), metrics.dump(2) + "\n");
  std::cout << eval::format_table(s.eval) << eval::format_cmap_table(s.consistency->result)
            << std::flush;
  return s;
}

// Step 5a: prediction (score >= 0.3) beside GT for the first `count` val
// samples; returns how many were drawn.
size_t draw_pictures(const predict::SplitPredictions& pred, const train::ExperimentConfig& cfg,
                     const std::string& dir, int count) {
  io::make_dirs(dir);
  const vis::BevView view = vis::BevView::from_range(cfg.data.pc_range);
  const size_t n = std::min(pred.tokens.size(), static_cast<size_t>(std::max(count, 0)));
  for (size_t i = 0; i < n; ++i) {
    const cv::Mat img = vis::draw_pred_beside_gt(pred.preds[i], pred.gts[i], view, 0.3);
    const std::string path = dir + "/" + std::to_string(i) + "_" + pred.tokens[i] + ".png";
    DTCL_CHECK(cv::imwrite(path, img), ErrorKind::kIo, path, "cannot write the picture");
  }
  return n;
}

// Step 5b: the first val scene through `dtcl vis --scene --video` (its
// frames merged into one map through the ego poses, and a video of its
// frames). Returns the scene's name.
std::string draw_scene(const data::Dataset& val, const train::ExperimentConfig& cfg,
                       const std::vector<std::string>& sets, const DemoPaths& paths) {
  const std::string scene = val.sample(0).current.scene;
  std::string classes;
  for (const std::string& c : cfg.data.classes) classes += (classes.empty() ? "" : ",") + c;
  Args a = {paths.data + "/config.yaml",
            "--results",
            paths.results(),
            "--classes",
            classes,
            "--scene",
            scene,
            "--out",
            paths.scene,
            "--video",
            paths.scene + "/" + scene + ".avi"};
  for (const std::string& s : sets) {
    a.push_back("--set");
    a.push_back(s);
  }
  std::cout << "demo: ";
  run_vis(a);
  std::cout << std::flush;
  return scene;
}

// "  name          before -> after    C-AP", the APs with 4 decimals.
std::string ap_row(const std::string& name, double before, double after, double c_ap) {
  char buf[112];
  std::snprintf(buf, sizeof(buf), "demo:   %-13s %.4f -> %.4f    %.4f\n", name.c_str(), before,
                after, c_ap);
  return buf;
}

// Step 6: what a person reads at the end.
void print_summary(const train::TrainResult& tr, const train::TrainConfig& tc, const Scored& before,
                   const Scored& after, size_t pictures, const std::string& scene,
                   const DemoPaths& paths, double demo_seconds) {
  const int64_t steps = std::max(tr.end_iter, tr.start_iter);
  std::string how =
      tr.start_iter > 0 ? " (resumed at step " + std::to_string(tr.start_iter) + ")" : "";
  if (stopped_by_budget(tr, tc)) {
    how += " -- STOPPED by the time budget of " + format_duration(60.0 * tc.time_budget_minutes) +
           " before the end of the schedule: this score is not the demo's reproducible number";
  } else if (tc.max_iters > 0 && !tr.completed && !tr.interrupted) {
    how += " (train.max_iters " + std::to_string(tc.max_iters) + " of the run)";
  } else if (tr.interrupted) {
    how += " -- interrupted; run the demo again to continue";
  } else if (tr.completed) {
    how += ", the whole schedule";
  }
  std::cout
      << "\ndemo: ---------------------------------------- summary\n"
      << "demo: training      " << steps << " of " << tr.total_iters << " steps" << how << "\n"
      << "demo: training time " << format_duration(tr.wall_seconds) << "; whole demo "
      << format_duration(demo_seconds) << "\n"
      << "demo: val AP        untrained -> trained    C-AP / C-mAP of the trained model, streamed ("
      << after.pred.tokens.size() << " samples)\n";
  const eval::CmapResult& cmap = after.consistency->result;
  for (size_t c = 0; c < after.eval.class_names.size(); ++c) {
    std::cout << ap_row(after.eval.class_names[c], before.eval.ap_mean[c], after.eval.ap_mean[c],
                        cmap.ap_mean[c]);
  }
  std::cout << ap_row("mAP", before.eval.map, after.eval.map, cmap.cmap) << "demo: pictures      "
            << paths.pictures << "/ (" << pictures << " PNG, prediction beside GT)\n"
            << "demo: scene map     " << paths.scene << "/scene_" << scene
            << "_merged.png (prediction beside GT)\n"
            << "demo: scene video   " << paths.scene << "/" << scene << ".avi\n"
            << "demo: numbers       " << paths.metrics() << ", " << paths.results() << "\n"
            << "demo: training log  " << paths.work << "/metrics.jsonl" << std::endl;
}

}  // namespace

int run_demo(const Args& args) {
  const Stopwatch demo_time;
  ArgParser p("demo",
              "Synthesise the built-in dataset if absent, train the tiny config's schedule, "
              "evaluate, draw.");
  p.option("--work-dir", "DIR", "output directory", "work_dirs/demo");
  p.option("--data", "DIR", "synthetic dataset directory", "data/synth_demo");
  p.option("--minutes", "M",
           "safety stop: end training after M minutes even before the end of the schedule "
           "(default: the config's train.time_budget_minutes)");
  p.option("--scenes", "N", "scenes of the world (synthesised when --data holds none)", "128");
  p.option("--pictures", "N", "validation samples drawn (prediction beside GT)", "6");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);

  DemoPaths paths;
  paths.data = fs::absolute(p.get("--data")).lexically_normal().string();
  paths.work = fs::absolute(p.get("--work-dir")).lexically_normal().string();
  paths.pictures = paths.work + "/pictures";
  paths.scene = paths.work + "/scene";
  std::vector<std::string> sets = p.all("--set");
  if (p.has("--minutes")) {
    const double minutes = p.get_double("--minutes");
    DTCL_CHECK(minutes > 0, ErrorKind::kUsage, "--minutes", "must be > 0, got ", minutes);
    sets.insert(sets.begin(), "train.time_budget_minutes=" + p.get("--minutes"));
  }

  ensure_dataset(paths.data, p.get_int("--scenes"));
  const auto rc = train::load_experiment(paths.data + "/config.yaml", sets);
  const auto& cfg = rc.config;
  // The GT of both splits, extracted once into the prepare cache that
  // training and evaluation read (a cache of another configuration of this
  // world is derived data and is rebuilt).
  prepare_splits(cfg.data, {cfg.data.train_split, cfg.data.val_split},
                 PrepareMode::kReplaceOutdated);
  const c10::Device device = parse_device(cfg.train.device);
  const auto val = data::make_dataset(cfg.data, cfg.data.val_split);
  DTCL_CHECK(val->size() > 0, ErrorKind::kData, paths.data, "the val split '", cfg.data.val_split,
             "' has no samples");
  const Scored before = score_untrained(*val, cfg, device);

  const train::TrainResult tr = train_schedule(rc, paths);

  const Scored after = score_trained(rc, tr, *val, device, before, paths);
  const size_t pictures = draw_pictures(after.pred, cfg, paths.pictures, p.get_int("--pictures"));
  const std::string scene = draw_scene(*val, cfg, sets, paths);
  print_summary(tr, cfg.train, before, after, pictures, scene, paths, demo_time.seconds());
  return 0;
}

}  // namespace dtcl::cli
