#include "train/experiment_config.h"

#include "core/io/atomic_file.h"

namespace dtcl::train {

ResolvedConfig load_experiment(const std::string& file, const std::vector<std::string>& overrides) {
  ResolvedConfig rc;
  rc.config = config::load<ExperimentConfig>(file, overrides);
  rc.source_file = file;
  rc.overrides = overrides;
  rc.yaml = config::to_yaml(rc.config);
  rc.hash = config::config_hash(rc.yaml);
  return rc;
}

void write_resolved(const ResolvedConfig& rc, const std::string& dir) {
  io::make_dirs(dir);
  std::string text = "# resolved from " + rc.source_file + "\n";
  for (const auto& o : rc.overrides) text += "# --set " + o + "\n";
  text += "# config hash " + rc.hash + "\n" + rc.yaml;
  io::write_file_atomic(dir + "/resolved_config.yaml", text);
}

}  // namespace dtcl::train
