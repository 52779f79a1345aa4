// Runs an ablation grid: trains and evaluates every variant of the grid on
// top of a base config and writes `<work_dir>/<grid>.md` and `.json` after
// each variant (a partial table survives an interrupted grid; re-running
// resumes each variant from its own checkpoints).
//
//   auto grid = load_ablation_grid("configs/ablation/modules.yaml");
//   auto rows = run_ablation("configs/dtcl_b_nusc.yaml", {}, grid, "work_dirs/abl", make_map_task);
#pragma once

#include <string>
#include <vector>

#include "train/ablation.h"
#include "train/run_training.h"

namespace dtcl::train {

/// Each variant trains in `<work_dir>/<variant name, sanitised>` with
/// `--resume auto`. A variant whose config is invalid or whose training
/// fails with a dtcl::Error gets {"error": message} and the grid goes on.
std::vector<AblationRow> run_ablation(const std::string& config_file,
                                      const std::vector<std::string>& base_overrides,
                                      const AblationGrid& grid, const std::string& work_dir,
                                      const TaskFactory& make_task);

/// "+VPPSM" → "plus_VPPSM", "v=3" → "v_3": letters, digits, '-', '_' kept.
std::string variant_dir_name(const std::string& name);

}  // namespace dtcl::train
