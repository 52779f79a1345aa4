#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_eval(const Args& args) {
  ArgParser p("eval", "Chamfer-AP evaluation: of a results file against GT, or of a checkpoint.");
  p.positional("CONFIG", "config file (with CKPT)", false);
  p.positional("CKPT", "checkpoint to run on the configured split", false);
  p.option("--results", "FILE", "results JSON (MapTR format)");
  p.option("--gt", "FILE", "ground-truth JSON (MapTR format)");
  p.option("--out", "FILE", "write metrics JSON here");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
