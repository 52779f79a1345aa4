#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_vis(const Args& args) {
  ArgParser p("vis", "Draw predictions beside GT, camera projections, rasters, merged scene maps, videos.");
  p.positional("CONFIG", "config file");
  p.option("--results", "FILE", "results JSON to draw");
  p.option("--out", "DIR", "output directory", "vis_out");
  p.option("--score-thr", "S", "hide predictions below this score", "0.3");
  p.option("--scene", "NAME", "scene to merge / render as a video");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
