#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_synth(const Args& args) {
  ArgParser p("synth", "Generate the synthetic driving world as a nuScenes (or AV2) dataset.");
  p.option("--out", "DIR", "output dataset root");
  p.option("--scenes", "N", "number of scenes", "8");
  p.option("--seed", "S", "random seed", "0");
  p.option("--size", "tiny|small|full", "image size preset", "tiny");
  p.option("--format", "nuscenes|av2", "dataset layout to write", "nuscenes");
  p.flag("--preview", "also write a contact sheet PNG of one frame");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
