#include "train/run_training.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "core/allocator.h"
#include "core/device.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/threads.h"
#include "ops/kernel_impl.h"

namespace dtcl::train {

std::string default_work_dir(const ExperimentConfig& cfg) { return "work_dirs/" + cfg.name; }

TrainResult run_training(const ResolvedConfig& rc, const RunOptions& opts,
                         const TaskFactory& make_task) {
  const ExperimentConfig& cfg = rc.config;
  const std::string work_dir = opts.work_dir.empty() ? default_work_dir(cfg) : opts.work_dir;
  const c10::Device device = parse_device(opts.device.empty() ? cfg.train.device : opts.device);
  Distributed dist(dist_env_from_environment(), std::chrono::seconds(cfg.train.dist_timeout_s));
  if (dist.is_main()) {
    io::make_dirs(work_dir);
    // Probe writability now: a read-only work dir is an error before any
    // training time is spent, not at the first checkpoint.
    io::write_file_atomic(work_dir + "/.write_test", "ok\n");
    std::filesystem::remove(work_dir + "/.write_test");
    write_resolved(rc, work_dir);
    log::info("config ", rc.source_file, " (hash ", rc.hash, "); work dir ", work_dir);
  }
  if (cfg.train.num_threads > 0 || dist.world_size() > 1) {
    // Several workers on one machine share its cores.
    const int cores = core_count();
    const int per =
        cfg.train.num_threads > 0 ? cfg.train.num_threads : std::max(1, cores / dist.world_size());
    configure_threads(per);
  }
  // Each step frees and allocates the same large tensors: keep them in the
  // allocator instead of faulting them in again (core/allocator.h).
  retain_freed_memory();
  if (dist.is_main())
    log::info(runtime_summary(), "; kernels: ", ops::kernel_threads(), " threads");
  torch::manual_seed(static_cast<uint64_t>(cfg.seed));

  std::unique_ptr<TrainTask> task = make_task(cfg, device, dist);
  TrainerOptions to;
  to.cfg = cfg.train;
  if (opts.single_step) {
    DTCL_CHECK(dist.world_size() == 1, ErrorKind::kUsage, "--dump-step",
               "records one process's step; run it without --nproc / WORLD_SIZE");
    to.cfg.max_iters = 1;
    to.cfg.eval_interval = 0;
    to.write_logs = false;
  }
  if (opts.deterministic) to.cfg.deterministic = true;
  to.batch_size = cfg.data.batch_size;
  to.seed = cfg.seed;
  to.work_dir = opts.single_step ? std::string() : work_dir;
  to.config_yaml = rc.yaml;
  to.config_hash = rc.hash;
  to.command_line = opts.command_line;
  to.resume = opts.resume;
  Trainer trainer(to, *task, dist);
  TrainResult r = trainer.run();
  if (dist.is_main()) {
    log::info("trained ", r.end_iter - r.start_iter, " iterations in ",
              format_duration(r.wall_seconds), " (data wait ",
              static_cast<int>(100 * r.data_seconds / std::max(r.wall_seconds, 1e-9)),
              "%); checkpoint ", r.last_checkpoint);
    if (!r.last_eval.is_null()) {
      io::write_file_atomic(work_dir + "/last_eval.json", r.last_eval.dump(2) + "\n");
    }
  }
  return r;
}

}  // namespace dtcl::train
