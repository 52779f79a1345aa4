// Ablation grids (every shipped grid loads and applies to the nuScenes
// config), and the result tables.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "test_paths.h"
#include "train/ablation.h"
#include "train/experiment_config.h"

namespace dtcl::train {
namespace {
namespace fs = std::filesystem;

TEST(AblationGrid, EveryShippedGridAppliesToTheNuScenesConfig) {
  const std::string base = test::source_dir() + "/configs/dtcl_b_nusc.yaml";
  int grids = 0;
  for (const auto& e : fs::directory_iterator(test::source_dir() + "/configs/ablation")) {
    if (e.path().extension() != ".yaml") continue;
    const AblationGrid g = load_ablation_grid(e.path().string());
    EXPECT_FALSE(g.variants.empty()) << e.path();
    for (const auto& v : g.variants) {
      EXPECT_NO_THROW(load_experiment(base, v.set)) << e.path() << " variant " << v.name;
    }
    ++grids;
  }
  // modules, MO loss, max v, temporal fusion, view transformer, hybrid, decoder
  EXPECT_EQ(grids, 7);
}

// The modules grid's baseline row is the MapTR baseline: the same model and
// loss sections and the same data the shipped maptr_baseline_nusc config has.
TEST(AblationGrid, ModulesBaselineRowIsTheMaptrBaseline) {
  const AblationGrid g = load_ablation_grid(test::source_dir() + "/configs/ablation/modules.yaml");
  ASSERT_EQ(g.variants.front().name, "baseline");
  const auto row =
      load_experiment(test::source_dir() + "/configs/dtcl_b_nusc.yaml", g.variants.front().set)
          .config;
  const auto maptr =
      load_experiment(test::source_dir() + "/configs/maptr_baseline_nusc.yaml").config;
  EXPECT_EQ(config::to_yaml(row.model), config::to_yaml(maptr.model));
  EXPECT_EQ(config::to_yaml(row.loss), config::to_yaml(maptr.loss));
  EXPECT_EQ(config::to_yaml(row.data), config::to_yaml(maptr.data));
}

TEST(AblationGrid, DuplicateNamesAreRejected) {
  const std::string dir = test::make_temp_dir("grid");
  io::write_file_atomic(dir + "/g.yaml",
                        "name: g\nvariants:\n  - {name: a, set: []}\n  - {name: a, set: []}\n");
  DTCL_EXPECT_THROW_WITH(load_ablation_grid(dir + "/g.yaml"),
                         "variants[1].name: duplicate variant name 'a'");
}

TEST(AblationGrid, MarkdownAndJsonTables) {
  AblationGrid g;
  g.name = "modules";
  g.description = "demo";
  std::vector<AblationRow> rows = {
      {"baseline",
       {"loss.mcl.enabled=false"},
       {{"mAP", 0.4567}, {"AP", {{"divider", 0.5}, {"boundary", 0.25}}}, {"fps", 3.256}}},
      {"+MCL", {}, {{"error", "boom"}}}};
  const std::string md = ablation_markdown(g, {"divider", "boundary"}, rows);
  EXPECT_EQ(md,
            "## modules\n\ndemo\n\n| variant | AP divider | AP boundary | mAP | FPS |\n"
            "|---|---:|---:|---:|---:|\n| baseline | 50.0 | 25.0 | 45.7 | 3.26 |\n"
            "| +MCL | — | — | — | — |\n\nFailed variants:\n- +MCL: boom\n");
  const auto j = ablation_json(g, rows);
  EXPECT_EQ(j["rows"].size(), 2u);
  EXPECT_EQ(j["rows"][0]["set"][0], "loss.mcl.enabled=false");
  EXPECT_DOUBLE_EQ(j["rows"][0]["result"]["mAP"].get<double>(), 0.4567);
}

}  // namespace
}  // namespace dtcl::train
