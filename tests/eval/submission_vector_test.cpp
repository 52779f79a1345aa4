// StreamMapNet / MapTracker submission_vector.json: round trips both ways,
// their class ids and axes, and the same mAP / C-mAP whichever format the
// results come in.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "eval/chamfer_ap.h"
#include "eval/consistency/cmap.h"
#include "eval/consistency/cmap_input.h"
#include "eval/map_json.h"
#include "eval/submission_vector.h"
#include "test_paths.h"

namespace dtcl::eval {
namespace {

const std::vector<std::string> kClasses{"divider", "ped_crossing", "boundary"};
const std::array<double, 4> kLidarRange{-15, -30, 15, 30};

ResultsFile sample_results(bool ids) {
  ResultsFile r;
  r.meta = {{"use_camera", true}};
  r.tokens = {"tokA", "tokB"};
  r.vectors = {
      {{0, 0.75, {{1.5, -20.25}, {1.5, 10.0}}}, {1, 0.5, {{-3, 4}, {-1, 4}, {-1, 6}, {-3, 4}}}},
      {{2, 0.125, {{14.0, 29.5}, {-14.0, -29.5}}}}};
  if (ids) r.track_ids = {{3, 9}, {4}};
  return r;
}

nlohmann::json load(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

TEST(SubmissionVector, WritesTheirClassIdsAndEgoAxes) {
  const std::string dir = test::make_temp_dir("subvec");
  write_submission_vector(dir + "/s.json", sample_results(true), kClasses, kLidarRange);
  const nlohmann::json j = load(dir + "/s.json");
  EXPECT_EQ(j["meta"]["output_format"], "vector");
  const auto& a = j["results"]["tokA"];
  // divider -> 1, ped_crossing -> 0 (their cat2id).
  EXPECT_EQ(a["labels"], nlohmann::json::array({1, 0}));
  EXPECT_EQ(a["scores"], nlohmann::json::array({0.75, 0.5}));
  EXPECT_EQ(a["global_ids"], nlohmann::json::array({3, 9}));
  // (x right, y forward) = (1.5, -20.25) is (x forward, y left) = (-20.25, -1.5).
  EXPECT_EQ(a["vectors"][0][0], nlohmann::json::array({-20.25, -1.5}));
  EXPECT_EQ(j["results"]["tokB"]["labels"], nlohmann::json::array({2}));
}

TEST(SubmissionVector, RoundTripsBothWays) {
  const std::string dir = test::make_temp_dir("subvec_rt");
  const ResultsFile r = sample_results(true);
  write_submission_vector(dir + "/s.json", r, kClasses, kLidarRange);
  const ResultsFile back = read_submission_vector(dir + "/s.json", kClasses, kLidarRange);
  ASSERT_EQ(back.tokens, r.tokens);
  EXPECT_EQ(back.track_ids, r.track_ids);
  for (size_t s = 0; s < r.tokens.size(); ++s) {
    ASSERT_EQ(back.vectors[s].size(), r.vectors[s].size());
    for (size_t k = 0; k < r.vectors[s].size(); ++k) {
      EXPECT_EQ(back.vectors[s][k].label, r.vectors[s][k].label);
      EXPECT_EQ(back.vectors[s][k].score, r.vectors[s][k].score);
      EXPECT_EQ(back.vectors[s][k].points, r.vectors[s][k].points);  // exact: a turn and back
    }
  }
  // Theirs -> ours -> theirs gives their file back (numbers exactly).
  write_results_file(dir + "/ours.json", back, kClasses);
  const ResultsFile ours = read_results_file(dir + "/ours.json", kClasses);
  write_submission_vector(dir + "/s2.json", ours, kClasses, kLidarRange);
  EXPECT_EQ(load(dir + "/s2.json")["results"], load(dir + "/s.json")["results"]);
  // Without identities no "global_ids" key.
  write_submission_vector(dir + "/s3.json", sample_results(false), kClasses, kLidarRange);
  EXPECT_FALSE(load(dir + "/s3.json")["results"]["tokA"].contains("global_ids"));
  EXPECT_TRUE(read_submission_vector(dir + "/s3.json", kClasses, kLidarRange).track_ids.empty());
}

TEST(SubmissionVector, AnEgoFrameRangeIsNotTurned) {
  const std::string dir = test::make_temp_dir("subvec_ego");
  write_submission_vector(dir + "/s.json", sample_results(false), kClasses, {-30, -15, 30, 15});
  EXPECT_EQ(load(dir + "/s.json")["results"]["tokA"]["vectors"][0][0],
            nlohmann::json::array({1.5, -20.25}));
}

TEST(SubmissionVector, ScoresTheSameInEitherFormat) {
  // GT with scenes and poses; results scored directly and via theirs.
  GtFile gt;
  gt.tokens = {"tokA", "tokB"};
  gt.vectors = {{{0, {{1.5, -20.0}, {1.5, 10.0}}}, {1, {{-3, 4}, {-1, 4}, {-1, 6}, {-3, 4}}}},
                {{2, {{14.0, 29.0}, {-14.0, -29.0}}}}};
  for (int i = 0; i < 2; ++i) {
    SequenceFrame f;
    f.scene = "sc";
    f.pose.translation = {0.0, 0.0, 0.0};
    gt.sequence.frames.push_back(f);
  }
  const std::string dir = test::make_temp_dir("subvec_score");
  const ResultsFile r = sample_results(true);
  write_submission_vector(dir + "/s.json", r, kClasses, kLidarRange);
  const ResultsFile via = read_submission_vector(dir + "/s.json", kClasses, kLidarRange);
  EvalOptions opt;
  opt.num_threads = 1;
  const EvalResult a = evaluate(pair_by_token(gt, r), opt);
  const EvalResult b = evaluate(pair_by_token(gt, via), opt);
  EXPECT_EQ(a.ap, b.ap);
  EXPECT_GT(a.map, 0.0);
  auto ca = pair_for_cmap(gt, r, "gt", "r");
  auto cb = pair_for_cmap(gt, via, "gt", "s");
  CmapOptions co;
  co.num_threads = 1;
  co.grid = cmap_layout(kLidarRange, ca);
  cmap_layout(kLidarRange, cb);
  EXPECT_EQ(evaluate_cmap(ca, co).ap, evaluate_cmap(cb, co).ap);
}

TEST(SubmissionVector, BadInputIsNamed) {
  const std::string dir = test::make_temp_dir("subvec_bad");
  io::write_file_atomic(dir + "/a.json", R"({"results": {"t": {"vectors": [[[0, 0], [1, 1]]], )"
                                         R"("scores": [0.5], "labels": [7]}}})");
  DTCL_EXPECT_THROW_WITH(read_submission_vector(dir + "/a.json", kClasses, kLidarRange),
                         dir +
                             "/a.json: sample t vector 0: label 7 is not one of their 3 classes "
                             "(0 ped_crossing, 1 divider, 2 boundary)");
  io::write_file_atomic(dir + "/b.json", R"({"results": {"t": {"vectors": [[[0, 0], [1, 1]]], )"
                                         R"("scores": [], "labels": [1]}}})");
  DTCL_EXPECT_THROW_WITH(read_submission_vector(dir + "/b.json", kClasses, kLidarRange),
                         dir +
                             "/b.json: sample t: \"vectors\", \"scores\", \"labels\" differ in "
                             "length (1, 0, 1)");
  ResultsFile r = sample_results(false);
  r.vectors[0][0].label = 5;
  DTCL_EXPECT_THROW_WITH(
      write_submission_vector(dir + "/c.json", r,
                              {"divider", "ped_crossing", "boundary", "a", "b", "lane"},
                              kLidarRange),
      "tokA: vector 0: class lane has no StreamMapNet / MapTracker id (they "
      "have ped_crossing, divider, boundary)");
}

}  // namespace
}  // namespace dtcl::eval
