// `dtcl eval --consistency` and `dtcl convert-results` end to end on a
// synthetic world written by `dtcl synth`: the GT file carries scenes and
// poses, perfect predictions score C-mAP 1 on every class with GT, the same
// numbers come back through StreamMapNet's submission format, and an old GT
// file without poses is refused naming the file and the key.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/io/atomic_file.h"
#include "run_dtcl.h"
#include "test_paths.h"

namespace {

using dtcl::test::run_dtcl;

nlohmann::json load(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

bool has(const std::string& out, const std::string& s) { return out.find(s) != std::string::npos; }

TEST(CliConsistency, GtCarriesPosesAndPerfectPredictionsScoreOne) {
  const std::string dir = dtcl::test::make_temp_dir("cli_cmap");
  auto r = run_dtcl("synth --out " + dir + " --scenes 2 --frames 4 --seed 3 --threads 2 --quiet " +
                    "--base-config " + dtcl::test::source_dir() + "/configs/dtcl_tiny_synth.yaml");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_dtcl("gt " + dir + "/config.yaml --split train --out " + dir + "/gt.json");
  ASSERT_EQ(r.code, 0) << r.output;
  nlohmann::json gt = load(dir + "/gt.json");
  ASSERT_FALSE(gt["GTs"].empty());
  for (const auto& s : gt["GTs"]) {
    ASSERT_TRUE(s.contains("scene_token")) << s.dump().substr(0, 200);
    ASSERT_EQ(s["model2global"]["rotation"].size(), 3u);
    ASSERT_EQ(s["model2global"]["translation"].size(), 3u);
  }
  // The GT as predictions (score 0.9): every class with GT scores 1.
  nlohmann::json res = {{"meta", nlohmann::json::object()}, {"results", nlohmann::json::array()}};
  for (const auto& s : gt["GTs"]) {
    nlohmann::json v = s["vectors"];
    for (auto& x : v) x["confidence_level"] = 0.9;
    res["results"].push_back({{"sample_token", s["sample_token"]}, {"vectors", v}});
  }
  dtcl::io::write_file_atomic(dir + "/res.json", res.dump());
  r = run_dtcl("eval --results " + dir + "/res.json --gt " + dir + "/gt.json --consistency --out " +
               dir + "/m.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "C-mAP")) << r.output;
  EXPECT_TRUE(has(r.output, "mean (mAP / C-mAP)")) << r.output;
  const nlohmann::json m = load(dir + "/m.json");
  const auto& c = m["consistency"];
  EXPECT_EQ(c["identities"], "built");
  for (const char* cls : {"divider", "ped_crossing", "boundary"}) {
    if (c["num_gts"][cls].get<int64_t>() == 0) continue;
    EXPECT_DOUBLE_EQ(c["C-AP_mean"][cls].get<double>(), 1.0) << cls << "\n" << r.output;
    EXPECT_DOUBLE_EQ(m["AP_mean"][cls].get<double>(), 1.0) << cls;
  }

  // Through StreamMapNet's format and back: the same numbers.
  r = run_dtcl("convert-results --results " + dir + "/res.json --to submission --out " + dir +
               "/submission_vector.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "axes turned")) << r.output;
  r = run_dtcl("eval --results " + dir +
               "/submission_vector.json --results-format submission --gt " + dir +
               "/gt.json --consistency --out " + dir + "/m2.json");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json m2 = load(dir + "/m2.json");
  EXPECT_EQ(m2["AP"], m["AP"]);
  EXPECT_EQ(m2["consistency"]["C-AP"], m["consistency"]["C-AP"]);

  // An old GT file (no scene_token / model2global): mAP works, C-mAP refuses.
  for (auto& s : gt["GTs"]) {
    s.erase("scene_token");
    s.erase("model2global");
  }
  dtcl::io::write_file_atomic(dir + "/old_gt.json", gt.dump());
  r = run_dtcl("eval --results " + dir + "/res.json --gt " + dir + "/old_gt.json");
  EXPECT_EQ(r.code, 0) << r.output;
  r = run_dtcl("eval --results " + dir + "/res.json --gt " + dir + "/old_gt.json --consistency");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "error: " + dir +
                                "/old_gt.json: C-mAP needs every sample's "
                                "\"scene_token\" and \"model2global\""))
      << r.output;
}

}  // namespace
