#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_prepare(const Args& args) {
  ArgParser p("prepare", "Build the cached per-split index (samples, calibration, GT) of a dataset.");
  p.positional("CONFIG", "config file");
  p.option("--split", "NAME", "split to prepare (default: train and val)");
  p.flag("--force", "rebuild even if a matching cache exists");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
