#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_train(const Args& args) {
  ArgParser p("train", "Train a model from a config.");
  p.positional("CONFIG", "config file");
  p.option("--work-dir", "DIR", "output directory (default: work_dirs/<config name>)");
  p.option("--resume", "auto|CKPT", "continue from the latest or a given checkpoint");
  p.option("--device", "cpu|cuda:N", "device (default: train.device)");
  p.option("--nproc", "N", "processes on this machine (distributed data parallel)", "1");
  p.flag("--deterministic", "deterministic algorithms and seeded loader order");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
