#include "train/ablation_runner.h"

#include <cctype>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"

namespace dtcl::train {

std::string variant_dir_name(const std::string& name) {
  std::string out;
  for (char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')
      out += c;
    else if (c == '+')
      out += "plus_";
    else
      out += '_';
  }
  return out.empty() ? "variant" : out;
}

std::vector<AblationRow> run_ablation(const std::string& config_file,
                                      const std::vector<std::string>& base_overrides,
                                      const AblationGrid& grid, const std::string& work_dir,
                                      const TaskFactory& make_task) {
  io::make_dirs(work_dir);
  std::vector<AblationRow> rows;
  std::vector<std::string> classes;
  for (size_t i = 0; i < grid.variants.size(); ++i) {
    const AblationVariant& v = grid.variants[i];
    log::info("ablation ", grid.name, ": variant ", i + 1, "/", grid.variants.size(), " '", v.name,
              "'");
    AblationRow row{v.name, v.set, nlohmann::json::object()};
    std::vector<std::string> overrides = base_overrides;
    overrides.insert(overrides.end(), v.set.begin(), v.set.end());
    try {
      const ResolvedConfig rc = load_experiment(config_file, overrides);
      if (classes.empty()) classes = rc.config.data.classes;
      RunOptions o;
      o.work_dir = work_dir + "/" + variant_dir_name(v.name);
      o.resume = ResumeFrom::latest();
      o.command_line = "dtcl ablate " + config_file + " (variant " + v.name + ")";
      const TrainResult r = run_training(rc, o, make_task);
      if (r.last_eval.is_null()) {
        row.result["error"] = "training finished without an evaluation";
      } else {
        row.result = r.last_eval;
      }
      row.result["work_dir"] = o.work_dir;
      row.result["config_hash"] = rc.hash;
    } catch (const Error& e) {
      log::error("ablation ", grid.name, ": variant '", v.name, "' failed: ", e.what());
      row.result = {{"error", std::string(e.what())}};
    }
    rows.push_back(row);
    io::write_file_atomic(work_dir + "/" + grid.name + ".md",
                          ablation_markdown(grid, classes, rows));
    io::write_file_atomic(work_dir + "/" + grid.name + ".json",
                          ablation_json(grid, rows).dump(2) + "\n");
  }
  return rows;
}

}  // namespace dtcl::train
