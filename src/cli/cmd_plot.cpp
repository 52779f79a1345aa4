#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "writers/curve_plot.h"

namespace dtcl::cli {

int run_plot(const Args& args) {
  ArgParser p("plot", "Draw the training curves of a work directory as PNG files.");
  p.positional("WORK_DIR", "training work directory");
  p.option("--out", "DIR", "output directory (default: WORK_DIR/plots)");
  if (!p.parse(args)) return 0;
  const std::string dir = p.pos(0);
  const std::string out = p.has("--out") ? p.get("--out") : dir + "/plots";
  const auto files = writers::plot_metrics(dir + "/metrics.jsonl", out);
  for (const auto& f : files) std::cout << f << "\n";
  return 0;
}

}  // namespace dtcl::cli
