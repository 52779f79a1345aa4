#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "train/ablation_runner.h"
#include "train/map_task.h"

namespace dtcl::cli {

int run_ablate(const Args& args) {
  ArgParser p(
      "ablate",
      "Train and evaluate a grid of named config variants; write Markdown and JSON tables.");
  p.positional("CONFIG", "base config file");
  p.option("--grid", "FILE", "ablation grid YAML (configs/ablation/...)");
  p.option("--work-dir", "DIR", "output directory");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  DTCL_CHECK(!p.get("--grid").empty(), ErrorKind::kUsage, "--grid", "a grid file is required");
  const train::AblationGrid grid = train::load_ablation_grid(p.get("--grid"));
  std::string work_dir = p.get("--work-dir");
  if (work_dir.empty()) {
    work_dir = train::default_work_dir(train::load_experiment(p.pos(0), p.all("--set")).config) +
               "_ablate";
  }
  // Each variant writes its evaluation results under its own work dir's
  // training run; the grid tables are the product here.
  const auto rows =
      train::run_ablation(p.pos(0), p.all("--set"), grid, work_dir, train::make_map_task);
  for (const auto& r : rows) {
    std::cout << "ablate: " << r.variant << ": " << r.result.dump() << "\n";
  }
  std::cout << "ablate: tables " << work_dir << "/" << grid.name << ".md and .json\n";
  return 0;
}

}  // namespace dtcl::cli
