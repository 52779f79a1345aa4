#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "train/experiment_config.h"

namespace dtcl::cli {

int run_config(const Args& args) {
  ArgParser p("config", "Print the resolved config (after _base_ and --set) and its hash.");
  p.positional("CONFIG", "config file");
  p.flag("--keys", "list every valid key with its type instead");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  if (p.has("--keys")) {
    for (const auto& k : config::list_keys<train::ExperimentConfig>()) {
      if (k.type == "moved") continue;  // an old name: its use is an error naming the new one
      std::cout << k.path << " : " << k.type << (k.doc.empty() ? "" : "  # ") << k.doc << "\n";
    }
    return 0;
  }
  const auto rc = train::load_experiment(p.pos(0), p.all("--set"));
  std::cout << "# config hash " << rc.hash << "\n" << rc.yaml;
  return 0;
}

}  // namespace dtcl::cli
