#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/device.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/synth/synth_dataset.h"
#include "eval/map_json.h"
#include "train/inference.h"
#include "train/map_task.h"
#include "train/run_training.h"
#include "vis/bev_render.h"

namespace dtcl::cli {
namespace {

namespace fs = std::filesystem;

// The checkout this binary belongs to: the nearest ancestor of the
// executable, else of the working directory, with configs/_base_.
std::string repository_root() {
  std::vector<fs::path> from;
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n > 0) from.push_back(fs::path(std::string(buf, static_cast<size_t>(n))).parent_path());
  from.push_back(fs::current_path());
  for (fs::path p : from) {
    while (!p.empty()) {
      std::error_code ec;
      if (fs::is_directory(p / "configs" / "_base_", ec)) return p.string();
      if (p == p.root_path()) break;
      p = p.parent_path();
    }
  }
  return "";
}

}  // namespace

int run_demo(const Args& args) {
  ArgParser p("demo", "Synthesise the built-in dataset if absent, train the tiny config, evaluate, draw.");
  p.option("--work-dir", "DIR", "output directory", "work_dirs/demo");
  p.option("--data", "DIR", "synthetic dataset directory", "data/synth_demo");
  p.option("--minutes", "M", "training time budget", "25");
  p.option("--scenes", "N", "scenes to synthesise when the dataset is absent", "16");
  p.option("--pictures", "N", "validation samples drawn (prediction beside GT)", "6");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);

  const std::string data_dir = fs::absolute(p.get("--data")).lexically_normal().string();
  const std::string work_dir = fs::absolute(p.get("--work-dir")).lexically_normal().string();
  const double minutes = p.get_double("--minutes");
  DTCL_CHECK(minutes > 0, ErrorKind::kUsage, "--minutes", "must be > 0, got ", minutes);

  // 1. The dataset.
  if (!fs::exists(data_dir + "/config.yaml")) {
    data::synth::SynthOptions so;
    so.out = data_dir;
    so.scenes = p.get_int("--scenes");
    so.seed = 0;
    const std::string repo = repository_root();
    DTCL_CHECK(!repo.empty(), ErrorKind::kUsage, "--data",
               "cannot find the repository's configs/ directory to synthesise the dataset");
    so.base_config = repo + "/configs/dtcl_tiny_synth.yaml";
    std::cout << "demo: synthesising " << so.scenes << " scenes into " << data_dir << "\n";
    const auto st = data::synth::generate_dataset(so);
    std::cout << "demo: " << st.frames << " frames (train " << st.train_scenes << " / val "
              << st.val_scenes << " scenes) in " << st.seconds << " s\n";
  } else {
    std::cout << "demo: using the dataset in " << data_dir << "\n";
  }

  std::vector<std::string> sets = p.all("--set");
  sets.insert(sets.begin(), "train.time_budget_minutes=" + p.get("--minutes"));
  const auto rc = train::load_experiment(data_dir + "/config.yaml", sets);
  const auto& cfg = rc.config;
  const c10::Device device = parse_device(cfg.train.device);
  auto val = data::make_dataset(cfg.data, cfg.data.val_split);

  // 2. The untrained model's score (same seed as training's initialisation).
  torch::manual_seed(static_cast<uint64_t>(cfg.seed));
  auto untrained = models::build_model(cfg.model, cfg.data);
  untrained->to(device);
  const auto p0 = train::predict_split(untrained, *val, cfg, device);
  const double map0 = train::evaluate_predictions(p0, cfg).map;
  std::cout << "demo: untrained mAP " << map0 << " on " << p0.tokens.size() << " val samples\n";

  // 3. Training within the budget (resumes a previous demo run).
  train::RunOptions ro;
  ro.work_dir = work_dir;
  ro.resume = "auto";
  ro.command_line = "dtcl demo";
  train::MapTaskOptions mo;
  mo.results_dir = work_dir + "/results";
  mo.config_hash = rc.hash;
  const train::TrainResult tr = train::run_training(rc, ro, train::map_task_factory(mo));

  // 4. Final evaluation of the best (else the latest) checkpoint.
  std::string ckpt = work_dir + "/checkpoints/best.ckpt";
  if (!fs::exists(ckpt)) ckpt = tr.last_checkpoint;
  if (!fs::exists(ckpt)) {
    for (const auto& e : fs::recursive_directory_iterator(work_dir)) {
      if (e.path().filename() == "best.ckpt") ckpt = e.path().string();
    }
  }
  auto model = models::build_model(cfg.model, cfg.data);
  if (!ckpt.empty() && fs::exists(ckpt)) train::load_model_weights(ckpt, model);
  model->to(device);
  const auto pred = train::predict_split(model, *val, cfg, device);
  const eval::EvalResult er = train::evaluate_predictions(pred, cfg);
  const std::string results = work_dir + "/results.json";
  train::write_results_json(results, pred, cfg, rc.hash, train::split_hash(val->name(), pred.tokens),
                            ckpt);
  nlohmann::json metrics = eval::metrics_to_json(er, train::eval_options(cfg));
  metrics["untrained_mAP"] = map0;
  metrics["fps"] = pred.fps();
  metrics["train_steps"] = tr.end_iter;
  metrics["train_seconds"] = tr.wall_seconds;
  metrics["checkpoint"] = ckpt;
  io::write_file_atomic(work_dir + "/metrics.json", metrics.dump(2) + "\n");
  std::cout << eval::format_table(er);

  // 5. Pictures: prediction beside GT for the first validation samples.
  const std::string pic_dir = work_dir + "/pictures";
  io::make_dirs(pic_dir);
  vis::BevView view;
  view.x_min = cfg.data.pc_range[0];
  view.y_min = cfg.data.pc_range[1];
  view.x_max = cfg.data.pc_range[2];
  view.y_max = cfg.data.pc_range[3];
  const size_t npic = std::min<size_t>(pred.tokens.size(), static_cast<size_t>(p.get_int("--pictures")));
  for (size_t i = 0; i < npic; ++i) {
    const cv::Mat img = vis::draw_pred_beside_gt(pred.preds[i], pred.gts[i], view, 0.3);
    const std::string path = pic_dir + "/" + std::to_string(i) + "_" + pred.tokens[i] + ".png";
    DTCL_CHECK(cv::imwrite(path, img), ErrorKind::kIo, path, "cannot write the picture");
  }

  std::cout << "demo: trained " << tr.end_iter << " steps in " << tr.wall_seconds << " s; mAP "
            << map0 << " (untrained) -> " << er.map << " (trained)\n"
            << "demo: dataset     " << data_dir << "\n"
            << "demo: checkpoint  " << ckpt << "\n"
            << "demo: results     " << results << "\n"
            << "demo: metrics     " << work_dir << "/metrics.json\n"
            << "demo: pictures    " << pic_dir << "/ (" << npic << " PNG)\n"
            << "demo: training log " << work_dir << "/metrics.jsonl\n";
  return 0;
}

}  // namespace dtcl::cli
