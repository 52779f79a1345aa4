#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/config/schema.h"
#include "test_paths.h"

namespace dtcl {
namespace {

enum class Mode { kFast, kExact };
DTCL_CONFIG_ENUM(Mode, {Mode::kFast, "fast"}, {Mode::kExact, "exact"})

struct HeadCfg {
  int num_queries = 50;
  double dropout = 0.1;
  Mode mode = Mode::kFast;
  std::vector<double> layer_weights{1.0, 1.0};
  template <class V>
  void visit(V& v) {
    v("num_queries", num_queries, "instance queries");
    v("dropout", dropout);
    v("mode", mode);
    v("layer_weights", layer_weights);
  }
  void validate(const config::Key& k) const {
    config::require(num_queries > 0, k / "num_queries", "must be > 0, got ", num_queries);
    config::require(dropout >= 0 && dropout < 1, k / "dropout", "must be in [0, 1), got ", dropout);
  }
};

struct RootCfg {
  std::string name = "x";
  bool flag = false;
  HeadCfg head;
  template <class V>
  void visit(V& v) {
    v("name", name);
    v("flag", flag);
    v("head", head);
  }
  void validate(const config::Key& k) const {
    config::require(!(flag && head.mode == Mode::kExact), k / "flag",
                    "flag cannot be combined with head.mode=exact");
  }
};

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::make_temp_dir("config"); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = dir_ + "/" + name;
    std::ofstream(p) << text;
    return p;
  }
  std::string dir_;
};

TEST_F(ConfigTest, BasesMergeInOrderThenTheFileItself) {
  write("a.yaml", "name: a\nhead: {num_queries: 10, dropout: 0.2, layer_weights: [1, 2, 3]}\n");
  write("b.yaml", "name: b\nhead: {num_queries: 20}\n");
  const auto f = write("c.yaml", "_base_: [a.yaml, b.yaml]\nhead: {mode: exact}\n");
  const auto cfg = config::load<RootCfg>(f);
  EXPECT_EQ(cfg.name, "b");                 // b overrides a
  EXPECT_EQ(cfg.head.num_queries, 20);      // b overrides a
  EXPECT_DOUBLE_EQ(cfg.head.dropout, 0.2);  // only a sets it; maps merge
  EXPECT_EQ(cfg.head.mode, Mode::kExact);   // the file itself is last
  EXPECT_EQ(cfg.head.layer_weights, (std::vector<double>{1, 2, 3}));
}

TEST_F(ConfigTest, ListsReplaceInsteadOfMerging) {
  write("a.yaml", "head: {layer_weights: [1, 2, 3]}\n");
  const auto f = write("b.yaml", "_base_: a.yaml\nhead: {layer_weights: [5]}\n");
  EXPECT_EQ(config::load<RootCfg>(f).head.layer_weights, (std::vector<double>{5}));
}

TEST_F(ConfigTest, NestedBasesResolveRelativeToTheirFile) {
  std::filesystem::create_directories(dir_ + "/sub");
  write("sub/base.yaml", "name: deep\n");
  write("sub/mid.yaml", "_base_: base.yaml\nflag: true\n");
  const auto f = write("top.yaml", "_base_: sub/mid.yaml\n");
  const auto cfg = config::load<RootCfg>(f);
  EXPECT_EQ(cfg.name, "deep");
  EXPECT_TRUE(cfg.flag);
}

TEST_F(ConfigTest, OverridesApplyLastAndAreTypeChecked) {
  const auto f = write("c.yaml", "head: {num_queries: 10}\n");
  const auto cfg =
      config::load<RootCfg>(f, {"head.num_queries=7", "head.layer_weights=[0.5, 2]", "name=run1"});
  EXPECT_EQ(cfg.head.num_queries, 7);
  EXPECT_EQ(cfg.head.layer_weights, (std::vector<double>{0.5, 2}));
  EXPECT_EQ(cfg.name, "run1");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(f, {"head.num_queries=abc"}),
                         "head.num_queries: expected an integer, got 'abc'");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(f, {"head.num_querys=3"}),
                         "--set head.num_querys: unknown key (did you mean head.num_queries?)");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(f, {"head.mode=slow"}),
                         "head.mode: expected one of {fast, exact}, got 'slow'");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(f, {"head"}),
                         "--set: expected key.path=value, got 'head'");
}

TEST_F(ConfigTest, UnknownKeyNamesFullPathAndClosestKey) {
  const auto f = write("c.yaml", "head:\n  num_qeries: 10\n");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(f),
                         "head.num_qeries: unknown key (did you mean head.num_queries?)");
  const auto g = write("d.yaml", "zzzzzzzzzzzz: 1\n");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(g), "zzzzzzzzzzzz: unknown key");
}

TEST_F(ConfigTest, TypeErrorsNameTheKeyAndExpectedType) {
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(write("a.yaml", "flag: 3\n")),
                         "flag: expected true or false, got '3'");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(write("b.yaml", "head: {dropout: [1]}\n")),
                         "head.dropout: expected a number, got a list");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(write("c.yaml", "head: 5\n")),
                         "head: expected a mapping of keys, got '5'");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(write("d.yaml", "head: {num_queries: 2.5}\n")),
                         "head.num_queries: expected an integer, got '2.5'");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(write("e.yaml", "head: {layer_weights: [1, x]}\n")),
                         "head.layer_weights[1]: expected a number, got 'x'");
}

TEST_F(ConfigTest, ValidateReportsRangeAndCrossFieldRules) {
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(write("a.yaml", "head: {num_queries: 0}\n")),
                         "head.num_queries: must be > 0, got 0");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(write("b.yaml", "head: {dropout: 1.5}\n")),
                         "head.dropout: must be in [0, 1), got 1.5");
  DTCL_EXPECT_THROW_WITH(
      config::load<RootCfg>(write("c.yaml", "flag: true\nhead: {mode: exact}\n")),
      "flag: flag cannot be combined with head.mode=exact");
}

TEST_F(ConfigTest, FileErrorsNameTheFile) {
  const std::string missing = dir_ + "/missing.yaml";
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(missing), missing + ": config file not found");
  const auto bad = write("bad.yaml", "head: [1, 2\n");
  DTCL_EXPECT_THROW_CONTAINS(config::load<RootCfg>(bad), bad + ": YAML syntax error at line");
  const auto nobase = write("nobase.yaml", "_base_: nothere.yaml\n");
  DTCL_EXPECT_THROW_WITH(config::load<RootCfg>(nobase),
                         nobase + ": _base_: base config not found: " + dir_ + "/nothere.yaml");
}

TEST_F(ConfigTest, BaseCyclesAreRejected) {
  write("a.yaml", "_base_: b.yaml\n");
  const auto b = write("b.yaml", "_base_: a.yaml\n");
  DTCL_EXPECT_THROW_CONTAINS(config::load<RootCfg>(b), "_base_ inheritance cycle");
}

TEST_F(ConfigTest, ResolvedYamlRoundTripsAndHashIsStable) {
  const auto f = write("a.yaml", "name: r\nhead: {num_queries: 9, mode: exact}\n");
  const auto cfg = config::load<RootCfg>(f);
  const std::string yaml = config::to_yaml(cfg);
  const auto again = config::load<RootCfg>(write("b.yaml", yaml));
  EXPECT_EQ(config::to_yaml(again), yaml);
  EXPECT_EQ(config::config_hash(yaml), config::config_hash(config::to_yaml(again)));
  const auto other = config::load<RootCfg>(f, {"head.num_queries=10"});
  EXPECT_NE(config::config_hash(config::to_yaml(other)), config::config_hash(yaml));
  EXPECT_EQ(config::config_hash(yaml).size(), 16u);
}

TEST(ConfigKeys, ListsEveryLeafWithItsType) {
  const auto keys = config::list_keys<RootCfg>();
  std::vector<std::string> got;
  for (const auto& k : keys) got.push_back(k.path + ":" + k.type);
  EXPECT_EQ(got, (std::vector<std::string>{"name:string", "flag:bool", "head.num_queries:int",
                                           "head.dropout:float", "head.mode:one of {fast, exact}",
                                           "head.layer_weights:list of float"}));
}

TEST(EditDistance, MatchesHandComputedValues) {
  EXPECT_EQ(config::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(config::edit_distance("", "abc"), 3u);
  EXPECT_EQ(config::edit_distance("num_qeries", "num_queries"), 1u);
}

TEST(Closest, BoundIsRelativeToTheKeyUnlessGiven) {
  const std::vector<std::string> names{"num_queries", "num_layers", "a_rather_long_key_name"};
  EXPECT_EQ(config::detail::closest("num_qeries", names), "num_queries");
  EXPECT_EQ(config::detail::closest("num_layres", names), "num_layers");
  EXPECT_EQ(config::detail::closest("aa", {"ab", "ac"}), "ab");  // the first of a tie
  EXPECT_EQ(config::detail::closest("zzz", names), "");
  // 18 characters, 4 edits away: within the default max(3, 18 / 2), not within 3.
  EXPECT_EQ(config::detail::closest("a_rathr_lng_ky_nme", names), "a_rather_long_key_name");
  EXPECT_EQ(config::detail::closest("a_rathr_lng_ky_nme", names, 3), "");
  EXPECT_EQ(config::detail::closest("num_qeries", names, 1), "num_queries");
  EXPECT_EQ(config::detail::closest("num_qeries", names, 0), "");
  EXPECT_EQ(config::detail::closest("x", {}, 3), "");
}

}  // namespace
}  // namespace dtcl

namespace dtcl {
namespace {

TEST(ConfigValues, IntegerRangesFollowTheFieldType) {
  int i = 0;
  config::read_value(YAML::Load("-3"), i, "a");
  EXPECT_EQ(i, -3);
  int8_t s = 0;
  config::read_value(YAML::Load("-128"), s, "c");
  EXPECT_EQ(s, -128);
  uint8_t u = 0;
  DTCL_EXPECT_THROW_WITH(config::read_value(YAML::Load("-1"), u, "b"),
                         "b: expected an integer in range, got '-1'");
  DTCL_EXPECT_THROW_WITH(config::read_value(YAML::Load("300"), u, "b"),
                         "b: expected an integer in range, got '300'");
  DTCL_EXPECT_THROW_WITH(config::read_value(YAML::Load("-129"), s, "c"),
                         "c: expected an integer in range, got '-129'");
}

}  // namespace
}  // namespace dtcl

namespace dtcl {
namespace {

// Resolved configs print numbers in their shortest round-trip form.
TEST(ConfigValues, DoublesPrintShortestAndReadBackExactly) {
  EXPECT_EQ(config::detail::format_double(3e-4), "0.0003");
  EXPECT_EQ(config::detail::format_double(0.1 * 3), "0.30000000000000004");
  EXPECT_EQ(config::detail::format_double(1.0), "1.0");
  EXPECT_EQ(config::detail::format_double(-2.5e-12), "-2.5e-12");
  EXPECT_EQ(config::detail::format_double(1.0 / 0.0), ".inf");
  HeadCfg h;
  h.dropout = 0.3;
  h.layer_weights = {0.1, 1.0};
  const std::string y = config::to_yaml(h);
  EXPECT_NE(y.find("dropout: 0.3\n"), std::string::npos) << y;
  EXPECT_NE(y.find("layer_weights: [0.1, 1.0]"), std::string::npos) << y;
  for (double v : {3e-4, 0.1 * 3, 1.0 / 3.0, 6.02214076e23}) {
    EXPECT_EQ(std::stod(config::detail::format_double(v)), v);
  }
}

}  // namespace
}  // namespace dtcl
