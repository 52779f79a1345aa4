// The --results / --gt / --classes inputs shared by `dtcl eval` and
// `dtcl vis`: the options, and the files read and paired by sample token.
//
//   add_results_options(p);
//   ...parse...
//   std::vector<eval::EvalSample> s = read_results_input(p, /*gt_required=*/true);
#pragma once

#include <array>
#include <string>
#include <vector>

#include "eval/chamfer_ap.h"
#include "eval/map_json.h"

namespace dtcl::cli {

class ArgParser;

/// Declares --results FILE, --gt FILE, --classes A,B,.., --results-format
/// maptr|submission (StreamMapNet / MapTracker submission_vector.json) and
/// --range XMIN,YMIN,XMAX,YMAX (the coordinates' range) on `p`.
void add_results_options(ArgParser& p, const std::string& gt_help);

/// The --range values (metres).
std::array<double, 4> results_range(const ArgParser& p);

/// The --results file in our convention, whatever its --results-format.
eval::ResultsFile read_results_any(const ArgParser& p);

/// The class names of --classes, by label index.
std::vector<std::string> results_classes(const ArgParser& p);

/// The --results file; with --gt, paired with it by token in GT order
/// (eval::pair_by_token: the token sets must agree), else in results order
/// with empty GT. --results is required, and --gt when `gt_required`
/// (dtcl::Error(kUsage) naming the option).
std::vector<eval::EvalSample> read_results_input(const ArgParser& p, bool gt_required);

/// The --gt and --results files as read (both required), parsed at the same
/// time unless --threads 1.
struct ResultsFiles {
  eval::GtFile gt;
  eval::ResultsFile results;
};
ResultsFiles read_results_files(const ArgParser& p);

}  // namespace dtcl::cli
