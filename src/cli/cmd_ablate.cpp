#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_ablate(const Args& args) {
  ArgParser p("ablate", "Train and evaluate a grid of named config variants; write Markdown and JSON tables.");
  p.positional("CONFIG", "base config file");
  p.option("--grid", "FILE", "ablation grid YAML (configs/ablation/...)");
  p.option("--work-dir", "DIR", "output directory");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
