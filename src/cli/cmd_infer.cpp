#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_infer(const Args& args) {
  ArgParser p("infer", "Run a checkpoint on a dataset sample or on raw camera images.");
  p.positional("CONFIG", "config file");
  p.positional("CKPT", "checkpoint");
  p.option("--sample", "TOKEN", "dataset sample token");
  p.multi("--image", "PATH", "camera image, in the config camera order (repeat 6x)");
  p.option("--calib", "FILE", "calibration JSON for raw images");
  p.option("--out", "DIR", "output directory", "infer_out");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
