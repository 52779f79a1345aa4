#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "models/pretrained.h"
#include "train/launcher.h"
#include "train/map_task.h"
#include "train/run_training.h"
#include "train/signals.h"

namespace dtcl::cli {

int run_train(const Args& args) {
  ArgParser p("train", "Train a model from a config.");
  p.positional("CONFIG", "config file");
  p.option("--work-dir", "DIR", "output directory (default: work_dirs/<config name>)");
  p.option("--resume", "auto|CKPT", "continue from the latest or a given checkpoint");
  p.option("--device", "cpu|cuda:N", "device (default: train.device)");
  p.option("--nproc", "N", "processes on this machine (distributed data parallel)", "1");
  p.flag("--deterministic", "deterministic algorithms and seeded loader order");
  p.option("--load-from", "CKPT",
           "start from a checkpoint's weights (ours or converted from MapTR), fresh optimiser "
           "and schedule (= --set train.load_from=CKPT)");
  p.option("--precision", "fp32|bf16",
           "backbone and neck precision on a CPU; bf16 needs AVX-512 BF16 "
           "(= --set train.precision=...)");
  p.option("--dump-step", "DIR",
           "run exactly one optimiser step, write everything it computed into DIR, stop "
           "(docs/losses.md)");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);

  const int nproc = p.get_int("--nproc");
  DTCL_CHECK(nproc >= 1, ErrorKind::kUsage, "--nproc", "must be >= 1, got ", nproc);
  std::string command_line = "dtcl train";
  for (const auto& a : args) command_line += " " + a;
  if (nproc > 1 && std::getenv("WORLD_SIZE") == nullptr) {
    // Re-run this command in nproc workers with torchrun's environment.
    std::vector<std::string> argv{"dtcl", "train"};
    for (size_t i = 0; i < args.size(); ++i) {
      if (args[i] == "--nproc") {
        ++i;
        continue;
      }
      if (args[i].rfind("--nproc=", 0) == 0) continue;
      argv.push_back(args[i]);
    }
    return train::launch_local_workers(nproc, "/proc/self/exe", argv);
  }

  std::vector<std::string> sets = p.all("--set");
  if (!p.get("--load-from").empty()) sets.push_back("train.load_from=" + p.get("--load-from"));
  if (!p.get("--precision").empty()) sets.push_back("train.precision=" + p.get("--precision"));
  const auto rc = train::load_experiment(p.pos(0), sets);
  const bool resume = !p.get("--resume").empty();
  // A run seeded by load_from takes the backbone from that checkpoint.
  const bool loads = !rc.config.train.load_from.empty();
  const std::string dump = p.get("--dump-step");
  DTCL_CHECK(dump.empty() || (nproc == 1 && std::getenv("WORLD_SIZE") == nullptr),
             ErrorKind::kUsage, "--dump-step", "records one process's step; drop --nproc");
  // Before any work: a real config without its ImageNet weights would
  // otherwise train ResNet-50 from scratch for days without a word.
  if (!resume && !loads) models::require_pretrained_file(rc.config.model.backbone.pretrained);
  train::RunOptions o;
  o.work_dir = p.get("--work-dir");
  // A step record keeps its resolved config beside it, not in a work dir.
  if (o.work_dir.empty()) o.work_dir = dump.empty() ? train::default_work_dir(rc.config) : dump;
  o.resume = train::ResumeFrom::parse(p.get("--resume"));
  o.device = p.get("--device");
  o.deterministic = p.has("--deterministic");
  o.command_line = command_line;
  o.single_step = !dump.empty();
  train::MapTaskOptions mo;
  mo.record_dir = dump;
  mo.results_dir = o.work_dir + "/results";
  mo.config_hash = rc.hash;
  // A resumed run takes every weight from its checkpoint; the ImageNet file
  // is still loaded when present, for a `--resume auto` that finds nothing.
  const std::string weights = models::resolve_pretrained_path(rc.config.model.backbone.pretrained);
  mo.load_pretrained =
      !loads && (!resume || (!weights.empty() && std::filesystem::is_regular_file(weights)));
  const train::TrainResult r = train::run_training(rc, o, train::map_task_factory(mo));
  const char* rank = std::getenv("RANK");
  if (rank == nullptr || std::string(rank) == "0") {
    std::cout << "train: steps " << r.start_iter << " -> " << r.end_iter << " of " << r.total_iters
              << " in " << r.wall_seconds << " s"
              << (r.skipped_steps > 0 ? ", skipped " + std::to_string(r.skipped_steps) : "")
              << (r.interrupted ? " (interrupted)" : "") << "\n";
    if (!r.last_eval.is_null() && r.last_eval.contains("mAP")) {
      std::cout << "train: last evaluation mAP " << r.last_eval["mAP"].get<double>() << "\n";
    }
    if (!r.last_checkpoint.empty()) std::cout << "train: checkpoint " << r.last_checkpoint << "\n";
    std::cout << "train: work dir " << o.work_dir << "\n";
  }
  return r.interrupted ? train::StopSignals::exit_code() : 0;
}

}  // namespace dtcl::cli
