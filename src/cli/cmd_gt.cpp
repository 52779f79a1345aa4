#include <algorithm>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "core/progress.h"
#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "data/gt_export.h"
#include "train/experiment_config.h"

namespace dtcl::cli {

int run_gt(const Args& args) {
  ArgParser p("gt", "Write the vector ground truth of a split in MapTR annotation format.");
  p.positional("CONFIG", "config file");
  p.option("--split", "NAME", "split", "val");
  p.option("--out", "FILE", "output JSON", "gt.json");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  const auto rc = train::load_experiment(p.pos(0), p.all("--set"));
  data::DataConfig cfg = rc.config.data;
  cfg.history_frames = 0;  // only the current frame's GT is written
  const std::string split = p.get("--split");
  auto ds = data::make_dataset(cfg, split);
  Progress bar("gt " + split, static_cast<int64_t>(ds->size()), "samples");
  const auto gts = data::collect_gt(*ds, std::max(1, cfg.num_workers), &bar);
  bar.finish();
  io::write_file_atomic(p.get("--out"), data::gt_annotations_json(gts, ds->class_names()));
  const auto counts = data::count_per_class(gts, ds->class_names().size());
  std::cout << "wrote " << p.get("--out") << ": " << gts.size() << " samples";
  for (size_t c = 0; c < counts.size(); ++c)
    std::cout << ", " << counts[c] << " " << ds->class_names()[c];
  std::cout << " (" << format_duration(bar.elapsed_seconds()) << ")\n";
  return 0;
}

}  // namespace dtcl::cli
