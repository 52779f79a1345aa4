#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_bench(const Args& args) {
  ArgParser p("bench", "Latency and FPS of a config (model only and end to end), or of the custom kernels.");
  p.positional("CONFIG", "config file", false);
  p.positional("CKPT", "checkpoint (random weights if omitted)", false);
  p.flag("--kernels", "benchmark each custom kernel against its reference");
  p.option("--iters", "N", "timed iterations", "10");
  p.option("--warmup", "N", "warm-up iterations", "2");
  p.option("--device", "cpu|cuda:N", "device", "cpu");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
