#include "cli/results_input.h"

#include <future>

#include "cli/args.h"
#include "core/error.h"
#include "eval/map_json.h"

namespace dtcl::cli {

void add_results_options(ArgParser& p, const std::string& gt_help) {
  p.option("--results", "FILE", "results JSON (MapTR format)");
  p.option("--gt", "FILE", gt_help);
  p.option("--classes", "A,B,..", "class names by label index", "divider,ped_crossing,boundary");
}

std::vector<std::string> results_classes(const ArgParser& p) { return p.get_list("--classes"); }

std::vector<eval::EvalSample> read_results_input(const ArgParser& p, bool gt_required) {
  DTCL_CHECK(p.has("--results"), ErrorKind::kUsage, "--results",
             "a results file is required; see dtcl ", p.command(), " --help");
  DTCL_CHECK(!gt_required || p.has("--gt"), ErrorKind::kUsage, "--gt",
             "a GT file is required; see dtcl ", p.command(), " --help");
  const std::vector<std::string> classes = results_classes(p);
  if (p.has("--gt")) {
    ResultsFiles f = read_results_files(p);
    return eval::pair_by_token(std::move(f.gt), std::move(f.results));
  }
  eval::ResultsFile res = eval::read_results_file(p.get("--results"), classes);
  std::vector<eval::EvalSample> out(res.tokens.size());
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].token = res.tokens[i];
    out[i].preds = std::move(res.vectors[i]);
  }
  return out;
}

ResultsFiles read_results_files(const ArgParser& p) {
  DTCL_CHECK(p.has("--results") && p.has("--gt"), ErrorKind::kUsage, "--results",
             "--results FILE and --gt FILE are required; see dtcl ", p.command(), " --help");
  const std::vector<std::string> classes = results_classes(p);
  // The two files are parsed at the same time unless --threads 1: on a
  // nuScenes-val-sized input reading them is most of the wall time.
  const bool parallel = !p.has("--threads") || p.get_int("--threads") != 1;
  auto gt = std::async(parallel ? std::launch::async : std::launch::deferred,
                       [&] { return eval::read_gt_file(p.get("--gt"), classes); });
  ResultsFiles f;
  f.results = eval::read_results_file(p.get("--results"), classes);
  f.gt = gt.get();
  return f;
}

}  // namespace dtcl::cli
