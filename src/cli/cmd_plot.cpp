#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_plot(const Args& args) {
  ArgParser p("plot", "Draw the training curves of a work directory as PNG files.");
  p.positional("WORK_DIR", "training work directory");
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
