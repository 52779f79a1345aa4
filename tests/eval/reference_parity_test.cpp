// Parity with an independent Python reference (numpy + shapely, GEOS 3.11):
// tools/maptr_eval_reference.py on the synthetic input below, written as
// MapTR JSON files. Reproduce with
//   dtcl eval --synthetic 300 ... (seed 5; see the script's docstring)
//   /usr/bin/python3 tools/maptr_eval_reference.py gt.json res.json
// The reference printed these values; ours agree to the last bit.
#include <gtest/gtest.h>

#include "eval/chamfer_ap.h"
#include "eval/synthetic_input.h"

namespace dtcl::eval {
namespace {

TEST(ChamferApPythonParity, SyntheticInputMatchesShapelyReference) {
  const auto samples = make_synthetic_eval_input({.num_samples = 300, .seed = 5});
  const EvalResult r = evaluate(samples, EvalOptions{});
  const std::vector<std::vector<double>> golden = {
      {0.24842888116836548, 0.5193549990653992, 0.6224566698074341},
      {0.18085911870002747, 0.46028250455856323, 0.572385311126709},
      {0.23850202560424805, 0.5034850239753723, 0.6125982403755188}};
  EXPECT_EQ(r.ap, golden);
  EXPECT_EQ(r.map, 0.43981697493129307);
}

}  // namespace
}  // namespace dtcl::eval
