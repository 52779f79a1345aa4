// `dtcl convert-results`: a results file from one codebase's format into the
// other's (MapTR / dtcl results JSON <-> StreamMapNet / MapTracker
// submission_vector.json; eval/submission_vector.h has the conventions).
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/results_input.h"
#include "core/error.h"
#include "eval/map_json.h"
#include "eval/submission_vector.h"

namespace dtcl::cli {

int run_convert_results(const Args& args) {
  ArgParser p("convert-results",
              "Convert a results file between MapTR / dtcl JSON (maptr) and StreamMapNet / "
              "MapTracker submission_vector.json (submission).");
  add_results_options(p, "not read by convert-results");
  p.option("--to", "NAME", "output format: maptr or submission");
  p.option("--out", "FILE", "output file");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  DTCL_CHECK(p.has("--results"), ErrorKind::kUsage, "--results", "an input file is required");
  DTCL_CHECK(p.has("--out"), ErrorKind::kUsage, "--out", "an output file is required");
  const std::string to = p.get("--to");
  DTCL_CHECK(to == "maptr" || to == "submission", ErrorKind::kUsage, "--to",
             "expected maptr or submission, got '", to, "'");
  const eval::ResultsFile r = read_results_any(p);
  if (to == "maptr") {
    eval::write_results_file(p.get("--out"), r, results_classes(p));
  } else {
    eval::write_submission_vector(p.get("--out"), r, results_classes(p), results_range(p));
  }
  size_t n = 0;
  for (const auto& v : r.vectors) n += v.size();
  std::cout << "wrote " << p.get("--out") << " (" << to << "): " << r.tokens.size() << " samples, "
            << n << " vectors" << (eval::turns_to_ego_axes(results_range(p)) ? ", axes turned" : "")
            << "\n";
  return 0;
}

}  // namespace dtcl::cli
