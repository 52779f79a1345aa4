#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_demo(const Args& args) {
  ArgParser p("demo", "Synthesise the built-in dataset if absent, train the tiny config, evaluate, draw.");
  p.option("--work-dir", "DIR", "output directory", "work_dirs/demo");
  p.option("--data", "DIR", "synthetic dataset directory", "data/synth_demo");
  p.option("--minutes", "M", "training time budget", "25");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
