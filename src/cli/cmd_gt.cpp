#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_gt(const Args& args) {
  ArgParser p("gt", "Write the vector ground truth of a split in MapTR annotation format.");
  p.positional("CONFIG", "config file");
  p.option("--split", "NAME", "split", "val");
  p.option("--out", "FILE", "output JSON", "gt.json");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
