#include "cli/commands.h"

#include <iostream>

#include "cli/args.h"

namespace dtcl::cli {

const std::vector<Command>& commands() {
  static const std::vector<Command> table = {
      {"demo", "synthesise the built-in dataset, train the tiny model, evaluate, draw", run_demo},
      {"synth", "generate the synthetic driving world in nuScenes / AV2 format", run_synth},
      {"prepare", "build and cache the per-split sample index of a dataset", run_prepare},
      {"gt", "write the vector ground truth of a split (MapTR annotation format)", run_gt},
      {"inspect", "print the schema and first rows of a Feather (Arrow IPC) file", run_inspect},
      {"train", "train a model from a config", run_train},
      {"eval", "Chamfer-AP evaluation of a results file or a checkpoint", run_eval},
      {"infer", "run a checkpoint on a sample or on raw camera images", run_infer},
      {"vis", "draw predictions, ground truth, rasters and merged scene maps", run_vis},
      {"bench", "latency / FPS of a config and of the custom kernels", run_bench},
      {"ablate", "train and evaluate a grid of config variants, write tables", run_ablate},
      {"plot", "draw the training curves of a work directory as PNG", run_plot},
      {"config", "print the resolved config (after _base_ and --set) and its hash", run_config},
      {"convert-weights", "import a MapTR / MapTRv2 checkpoint as a dtcl checkpoint",
       run_convert_weights},
      {"convert-results",
       "convert a results file between MapTR / dtcl JSON and StreamMapNet / MapTracker "
       "submission_vector.json",
       run_convert_results},
  };
  return table;
}

int not_available(const ArgParser& parser) {
  std::cerr << "dtcl " << parser.command()
            << ": this subcommand is not available in this build yet; see README.md, "
               "section 'Status'\n";
  return 2;
}

}  // namespace dtcl::cli
