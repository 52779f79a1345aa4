// Every shipped config (configs/*.yaml) is a claim about the method it
// trains. Each runs one training step — the real model and BEV sizes, tiny
// images, no ImageNet file — on a synthetic world of its dataset format, and
// the loss families it logs must be those docs/training.md's table names for
// it. After the step every trainable parameter is reached by the loss.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/config/schema.h"
#include "data/data_config.h"
#include "synth_test_options.h"
#include "test_paths.h"
#include "train/map_task.h"

namespace dtcl::train {
namespace {

namespace fs = std::filesystem;

// A small world per format, generated once per test process.
const std::string& world(synth::OutputFormat format) {
  static std::map<synth::OutputFormat, std::string> roots;
  auto it = roots.find(format);
  if (it != roots.end()) return it->second;
  const bool av2 = format == synth::OutputFormat::kAv2;
  auto o = test::synth_test_options(av2 ? "shipped_av2" : "shipped_nusc", 2, 2, 7);
  o.format = format;
  synth::generate_dataset(o);
  return roots[format] = o.out;
}

// docs/training.md, "Loss families of the shipped configs": | `name` | a, b |.
std::map<std::string, std::set<std::string>> documented_families() {
  const std::string path = test::source_dir() + "/docs/training.md";
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::map<std::string, std::set<std::string>> out;
  const std::regex row(R"(^\| `([a-z0-9_]+)\.yaml` \| ([a-z0-9_, -]+) \|)");
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, row)) continue;
    std::set<std::string> fam;
    std::stringstream ss(m[2].str());
    std::string f;
    while (std::getline(ss, f, ',')) {
      f.erase(0, f.find_first_not_of(' '));
      f.erase(f.find_last_not_of(' ') + 1);
      fam.insert(f);
    }
    out[m[1].str()] = fam;
  }
  return out;
}

// The family of a logged term name (criterion.h lists the names).
std::string family(const std::string& name) {
  if (name == "loss_ins_var_one2many" || name == "loss_ins_dist_one2many") return "vppsm";
  const std::string o2m = "_one2many";
  if (name.size() > o2m.size() && name.compare(name.size() - o2m.size(), o2m.size(), o2m) == 0)
    return "one2many";
  if (name == "loss_ins_var" || name == "loss_ins_dist" || name == "loss_vppsm_seg") return "vppsm";
  if (name == "loss_seg" || name == "loss_pv_seg") return "seg";
  if (name == "loss_cst") return "aifcl";
  if (name == "loss_mo") return "mcl";
  if (name == "loss_depth") return "depth";
  return "detection";
}

std::vector<std::string> shipped_configs() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(test::source_dir() + "/configs")) {
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

class ShippedConfig : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedConfig, OneStepTrainsTheDocumentedLossFamilies) {
  const std::string name = GetParam();
  const std::string file = test::source_dir() + "/configs/" + name + ".yaml";
  const auto table = documented_families();
  ASSERT_TRUE(table.count(name)) << name << ".yaml has no row in docs/training.md's loss table";

  // The world of the config's format, read as the shipped config reads it.
  const auto shipped = load_experiment(file, {"model.backbone.pretrained=none"}).config;
  const bool av2 = shipped.data.dataset == data::DatasetKind::kArgoverse2;
  const std::string root = world(av2 ? synth::OutputFormat::kAv2 : synth::OutputFormat::kNuscenes);
  const auto synth_data = config::load_section<data::DataConfig>(root + "/config.yaml", "data");
  std::vector<std::string> sets{"data.root=" + root, "model.backbone.pretrained=none",
                                "train.accumulate=1", "data.batch_size=1"};
  if (av2) {
    sets.push_back("data.av2.image_pad_size=" + std::to_string(synth_data.av2.image_pad_size));
  } else {
    sets.push_back("data.version=" + synth_data.version);
    sets.push_back("data.splits_file=" + synth_data.splits_file);
  }
  const ExperimentConfig cfg = load_experiment(file, sets).config;
  EXPECT_EQ(cfg.model.num_queries, shipped.model.num_queries);
  EXPECT_EQ(cfg.data.bev_h, shipped.data.bev_h);

  MapTask task(cfg, torch::kCPU);
  DistEnv env;
  Distributed single(env, std::chrono::seconds(30));
  task.model().train();
  const LossTerms t = forward_single(task, {{0}, 0});
  ASSERT_TRUE(std::isfinite(t.total.item<double>()));
  std::set<std::string> logged;
  for (const auto& [term, v] : t.terms) logged.insert(family(term));
  EXPECT_EQ(logged, table.at(name))
      << name << " logs other loss families than docs/training.md says";

  // Every trainable parameter is connected to the loss: its gradient is
  // defined after backward. (Its value may still be exactly zero in the first
  // step where a layer downstream starts at zero — mmcv's zero-initialised
  // attention weights and offsets, zero-init residual BatchNorm — and moves
  // from the second step on.)
  t.total.backward();
  std::string unconnected;
  for (const auto& p : task.model().named_parameters()) {
    if (p.value().requires_grad() && !p.value().grad().defined()) unconnected += " " + p.key();
  }
  EXPECT_TRUE(unconnected.empty())
      << name << ": trainable parameters the loss never reaches:" << unconnected;
}

INSTANTIATE_TEST_SUITE_P(AllConfigs, ShippedConfig, ::testing::ValuesIn(shipped_configs()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace dtcl::train
