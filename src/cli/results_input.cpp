#include "cli/results_input.h"

#include <future>

#include "cli/args.h"
#include "core/error.h"
#include "eval/map_json.h"
#include "eval/submission_vector.h"

namespace dtcl::cli {

void add_results_options(ArgParser& p, const std::string& gt_help) {
  p.option("--results", "FILE", "results JSON (MapTR format)");
  p.option("--gt", "FILE", gt_help);
  p.option("--classes", "A,B,..", "class names by label index", "divider,ped_crossing,boundary");
  p.option("--results-format", "NAME",
           "maptr (MapTR / dtcl results JSON) or submission (StreamMapNet / MapTracker "
           "submission_vector.json)",
           "maptr");
  p.option("--range", "XMIN,YMIN,XMAX,YMAX",
           "range of our coordinates in metres (longer along y: x right / y forward, turned to "
           "MapTracker's x forward / y left for C-mAP and submission files)",
           "-15,-30,15,30");
}

std::array<double, 4> results_range(const ArgParser& p) {
  const std::vector<std::string> items = p.get_list("--range");
  DTCL_CHECK(items.size() == 4, ErrorKind::kUsage, "--range",
             "expected xmin,ymin,xmax,ymax in metres, got '", p.get("--range"), "'");
  std::array<double, 4> r{};
  for (size_t i = 0; i < 4; ++i) {
    size_t pos = 0;
    try {
      r[i] = std::stod(items[i], &pos);
    } catch (...) {
      pos = 0;
    }
    DTCL_CHECK(pos == items[i].size() && pos > 0, ErrorKind::kUsage, "--range",
               "expected xmin,ymin,xmax,ymax in metres, got '", p.get("--range"), "'");
  }
  DTCL_CHECK(r[0] < r[2] && r[1] < r[3], ErrorKind::kUsage, "--range",
             "expected xmin < xmax and ymin < ymax, got '", p.get("--range"), "'");
  return r;
}

eval::ResultsFile read_results_any(const ArgParser& p) {
  const std::string fmt = p.get("--results-format");
  if (fmt == "maptr") return eval::read_results_file(p.get("--results"), results_classes(p));
  DTCL_CHECK(fmt == "submission", ErrorKind::kUsage, "--results-format",
             "expected maptr or submission, got '", fmt, "'");
  return eval::read_submission_vector(p.get("--results"), results_classes(p), results_range(p));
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
  eval::ResultsFile res = read_results_any(p);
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
  f.results = read_results_any(p);
  f.gt = gt.get();
  return f;
}

}  // namespace dtcl::cli
