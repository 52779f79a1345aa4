// `dtcl convert-weights`: a checkpoint written under MapTR-tiny R50 GKT's
// parameter names (tests/train/data/maptr_tiny_r50_gkt_names.txt, the
// output of tools/make_maptr_checkpoint.py --list, derived from MapTR's
// source independently of our table) lands tensor for tensor where the
// table says in the network of configs/maptr_baseline_nusc.yaml; every
// kind of mismatch is reported by key name; the reader refuses pickles that
// are not a tensor state dict.
#include "weights/weight_convert.h"

#include <caffe2/serialize/inline_container.h>
#include <gtest/gtest.h>
#include <torch/serialize.h>
#include <torch/torch.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "models/dtcl_mapper.h"
#include "models/state_dict_io.h"
#include "test_paths.h"
#include "train/checkpoint.h"
#include "train/converted_checkpoint.h"
#include "train/experiment_config.h"
#include "train/optimizer.h"

namespace dtcl::weights {
namespace {

using namespace dtcl::train;  // configs, checkpoints and optimiser groups

using Names = std::vector<std::pair<std::string, std::vector<int64_t>>>;

Names read_names(const std::string& path) {
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  Names out;
  std::string line;
  while (std::getline(f, line)) {
    const auto tab = line.find('\t');
    std::vector<int64_t> shape;
    std::stringstream dims(line.substr(tab + 1));
    for (std::string d; std::getline(dims, d, ',');) shape.push_back(std::stoll(d));
    out.emplace_back(line.substr(0, tab), shape);
  }
  return out;
}

/// Seeded random tensors under `names` (BN counters as int64 scalars).
std::map<std::string, torch::Tensor> random_source(const Names& names, uint64_t seed) {
  torch::manual_seed(seed);
  std::map<std::string, torch::Tensor> sd;
  for (const auto& [k, s] : names) {
    sd[k] = k.find("num_batches_tracked") != std::string::npos
                ? torch::randint(0, 1000, {}, torch::kLong)
                : torch::randn(s);
  }
  return sd;
}

/// torch.save-compatible zip of {"meta": plain values, "state_dict": sd},
/// the layout of mmcv's save_checkpoint, written with libtorch's pickler.
void write_mmdet_checkpoint(const std::string& path,
                            const std::map<std::string, torch::Tensor>& sd) {
  c10::Dict<std::string, at::Tensor> state;
  for (const auto& [k, t] : sd) state.insert(k, t);
  c10::impl::GenericDict meta(c10::StringType::get(), c10::AnyType::get());
  meta.insert("mmcv_version", std::string("1.4.0"));
  meta.insert("epoch", int64_t{24});
  meta.insert("lr", 6e-4);
  meta.insert("fp16", false);
  meta.insert("best", c10::IValue());
  meta.insert("CLASSES",
              c10::ivalue::Tuple::create(
                  {std::string("divider"), std::string("ped_crossing"), std::string("boundary")}));
  c10::impl::GenericDict root(c10::StringType::get(), c10::AnyType::get());
  root.insert("meta", meta);
  root.insert("state_dict", state);
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(root));
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

models::DTCLMapper build(const ResolvedConfig& rc) {
  return models::build_model(rc.config.model, data::model_data_spec(rc.config.data));
}

const WeightRule& rule_of(const std::string& key, std::string* target) {
  for (const auto& r : weight_rules(SourceFormat::kMapTR)) {
    if (auto t = match_weight_rule(r, key)) {
      *target = *t;
      return r;
    }
  }
  ADD_FAILURE() << "no rule for " << key;
  static const WeightRule none{"", "", WeightTransform::kDrop, ""};
  return none;
}

TEST(WeightConvert, MapTRTinyLandsWhereTheTableSays) {
  const std::string names_file =
      test::source_dir() + "/tests/train/data/maptr_tiny_r50_gkt_names.txt";
  const Names names = read_names(names_file);
  ASSERT_EQ(names.size(), 590u);
  const std::string dir = test::make_temp_dir("maptr_conv");
  const auto sd = random_source(names, 3);
  write_mmdet_checkpoint(dir + "/maptr.pth", sd);

  const auto rc = load_experiment(test::source_dir() + "/configs/maptr_baseline_nusc.yaml", {});
  auto model = build(rc);
  const auto read = models::read_state_dict(dir + "/maptr.pth");
  ASSERT_EQ(read.size(), sd.size());
  const ConvertReport rep =
      convert_weights(read, SourceFormat::kMapTR, rc.config.model, *model, {});
  EXPECT_TRUE(rep.problems.empty());
  EXPECT_EQ(rep.dropped, std::vector<std::string>{"pts_bbox_head.code_weights"});

  std::map<std::string, torch::Tensor> ours;
  for (const auto& p : model->named_parameters(true)) ours[p.key()] = p.value();
  for (const auto& b : model->named_buffers(true)) ours[b.key()] = b.value();
  // Every model tensor is filled, by exactly one source tensor.
  EXPECT_EQ(rep.copied, static_cast<int64_t>(ours.size()));
  EXPECT_EQ(rep.copied + 1, static_cast<int64_t>(sd.size()));

  for (const auto& [key, src] : sd) {
    std::string target;
    const WeightRule& r = rule_of(key, &target);
    if (r.transform == WeightTransform::kDrop) continue;
    ASSERT_TRUE(ours.count(target)) << key << " -> " << target;
    const torch::Tensor& dst = ours[target];
    switch (r.transform) {
      case WeightTransform::kCopy:
        EXPECT_TRUE(torch::equal(dst, src.to(dst.scalar_type()))) << key << " -> " << target;
        break;
      case WeightTransform::kLeadingRows:
        // level_embeds [4, 256] → the one level's row.
        EXPECT_EQ(src.size(0), 4);
        EXPECT_TRUE(torch::equal(dst, src.narrow(0, 0, 1))) << key;
        break;
      case WeightTransform::kGktTapOrder: {
        // 4 heads x 15 taps; MapTR tap kx*3 + ky (x-major), ours ky*5 + kx.
        ASSERT_EQ(src.size(0), 60);
        for (int64_t h = 0; h < 4; ++h)
          for (int64_t ky = 0; ky < 3; ++ky)
            for (int64_t kx = 0; kx < 5; ++kx)
              EXPECT_TRUE(torch::equal(dst[h * 15 + ky * 5 + kx], src[h * 15 + kx * 3 + ky]))
                  << key << " head " << h << " tap (" << ky << ", " << kx << ")";
        break;
      }
      default: ADD_FAILURE() << key << ": a MapTR rule with a MapTRv2-only transform";
    }
  }
  // Spot checks of the table itself against hand-written names.
  EXPECT_TRUE(torch::equal(ours["decoder.layers.5.self_attn.in_proj_weight"],
                           sd.at("pts_bbox_head.transformer.decoder.layers.5.attentions.0.attn."
                                 "in_proj_weight")));
  EXPECT_TRUE(torch::equal(ours["encoder.can_bus_norm.weight"],
                           sd.at("pts_bbox_head.transformer.can_bus_mlp.norm.weight")));
  EXPECT_TRUE(torch::equal(ours["backbone.layer3.5.bn2.running_var"],
                           sd.at("img_backbone.layer3.5.bn2.running_var")));
  EXPECT_TRUE(torch::equal(ours["decoder.cls_branches.2.seq.4.bias"],
                           sd.at("pts_bbox_head.cls_branches.2.4.bias")));

  // The written checkpoint loads for eval / infer and for train --resume.
  write_converted_checkpoint(dir + "/maptr.ckpt", model, rc, rep, dir + "/maptr.pth",
                             SourceFormat::kMapTR, "test");
  auto again = build(rc);
  const CheckpointMeta meta = load_model_weights(dir + "/maptr.ckpt", *again);
  EXPECT_EQ(meta.config_hash, rc.hash);
  EXPECT_EQ(meta.extra["converted_from"]["format"], "maptr");
  EXPECT_TRUE(torch::equal(again->decoder->reg_branches[3]->as<models::MlpImpl>()->last->weight,
                           sd.at("pts_bbox_head.reg_branches.3.4.weight")));
  auto resumed = build(rc);
  auto groups = make_param_groups(*resumed, rc.config.train.optimizer, 1e-3);
  auto opt = build_adamw(groups, rc.config.train.optimizer);
  EXPECT_NO_THROW(load_checkpoint(dir + "/maptr.ckpt", *resumed, opt.get()));
}

TEST(WeightConvert, MapTRv2LandsWhereTheTableSays) {
  const Names names =
      read_names(test::source_dir() + "/tests/train/data/maptrv2_nusc_r50_names.txt");
  const auto sd = random_source(names, 5);
  const auto rc = load_experiment(test::source_dir() + "/configs/maptrv2_nusc.yaml", {});
  auto model = build(rc);
  const ConvertReport rep =
      convert_weights(sd, SourceFormat::kMapTRv2, rc.config.model, *model, {});
  EXPECT_TRUE(rep.problems.empty());
  std::map<std::string, torch::Tensor> ours;
  for (const auto& p : model->named_parameters(true)) ours[p.key()] = p.value();
  for (const auto& b : model->named_buffers(true)) ours[b.key()] = b.value();
  EXPECT_EQ(rep.copied, static_cast<int64_t>(ours.size()));
  // Dropped: code_weights, the 2 BCE pos_weight buffers, dx / bx / nx, 2
  // positional encodings, level / camera embeddings, 6 can_bus tensors (the
  // config builds the seg heads: copied).
  EXPECT_EQ(rep.dropped.size(), 1u + 2u + 3u + 2u + 2u + 6u);
  const std::string t = "pts_bbox_head.transformer.";
  const std::string d = t + "encoder.depth_net.";
  auto src = [&](const std::string& k) { return sd.at(k); };
  // Decoupled decoder: attentions.1 = intra-instance, norms.1 after it.
  EXPECT_TRUE(torch::equal(ours["decoder.layers.2.point_attn.in_proj_weight"],
                           src(t + "decoder.layers.2.attentions.1.attn.in_proj_weight")));
  EXPECT_TRUE(torch::equal(ours["decoder.layers.2.norm_point.bias"],
                           src(t + "decoder.layers.2.norms.1.bias")));
  EXPECT_TRUE(
      torch::equal(ours["decoder.layers.2.norm3.bias"], src(t + "decoder.layers.2.norms.3.bias")));
  EXPECT_TRUE(torch::equal(ours["decoder.layers.4.cross_attn.sampling_offsets.weight"],
                           src(t + "decoder.layers.4.attentions.2.sampling_offsets.weight")));
  EXPECT_EQ(ours["instance_embedding.weight"].size(0), 350);
  // Camera vector: ours (.., a10, a11, t0, ..) at 6, 7, 8 = MapTRv2's 7, 8, 6.
  const auto bn = ours["lss.depthnet.cam_bn.running_mean"];
  const auto bn_src = src(d + "bn.running_mean");
  for (auto [o, m] :
       std::vector<std::pair<int, int>>{{5, 5}, {6, 7}, {7, 8}, {8, 6}, {9, 9}, {21, 21}})
    EXPECT_EQ(bn[o].item<float>(), bn_src[m].item<float>()) << o;
  EXPECT_TRUE(torch::equal(ours["lss.depthnet.depth_mlp.0.weight"].select(1, 8),
                           src(d + "depth_mlp.fc1.weight").select(1, 6)));
  // reduce_conv's bias folded into the BN mean: mean' = mean - bias.
  EXPECT_TRUE(
      torch::allclose(ours["lss.depthnet.reduce.1.running_mean"],
                      src(d + "reduce_conv.1.running_mean") - src(d + "reduce_conv.0.bias")));
  EXPECT_TRUE(torch::equal(ours["lss.depthnet.aspp.project.0.weight"],
                           src(d + "depth_conv.3.conv1.weight")));
  EXPECT_TRUE(torch::equal(ours["lss.depthnet.depth_blocks.2.bn2.running_var"],
                           src(d + "depth_conv.2.bn2.running_var")));
  EXPECT_TRUE(
      torch::equal(ours["lss.downsample.7.weight"], src(t + "encoder.downsample.7.weight")));
}

// MapTRv2's auxiliary heads land in models/seg_head.h's convs when the
// config builds them and are dropped when it does not; the pos_weight
// buffers mmcv saves of the BCE losses are dropped either way, and a key
// of no rule is still refused.
TEST(WeightConvert, MapTRv2SegHeadsAndLossBuffers) {
  const Names names =
      read_names(test::source_dir() + "/tests/train/data/maptrv2_nusc_r50_names.txt");
  auto sd = random_source(names, 9);
  ASSERT_TRUE(sd.count("pts_bbox_head.loss_seg.loss_fn.pos_weight"));
  sd["pts_bbox_head.loss_seg.loss_fn.pos_weight"] = torch::tensor({4.0f});
  sd["pts_bbox_head.loss_pv_seg.loss_fn.pos_weight"] = torch::tensor({1.0f});
  const std::string cfg = test::source_dir() + "/configs/maptrv2_nusc.yaml";
  auto has = [](const ConvertReport& r, const std::string& k) {
    return std::find(r.dropped.begin(), r.dropped.end(), k) != r.dropped.end();
  };
  {
    const auto rc = load_experiment(cfg, {});
    ASSERT_TRUE(rc.config.model.aux_seg.bev && rc.config.model.aux_seg.pv);
    auto model = build(rc);
    const auto rep = convert_weights(sd, SourceFormat::kMapTRv2, rc.config.model, *model, {});
    EXPECT_TRUE(rep.problems.empty());
    EXPECT_TRUE(
        torch::equal(model->seg_head->conv1->weight, sd.at("pts_bbox_head.seg_head.0.weight")));
    EXPECT_TRUE(torch::equal(model->seg_head->conv2->bias, sd.at("pts_bbox_head.seg_head.2.bias")));
    EXPECT_TRUE(torch::equal(model->pv_seg_head->conv2->weight,
                             sd.at("pts_bbox_head.pv_seg_head.2.weight")));
    EXPECT_TRUE(has(rep, "pts_bbox_head.loss_seg.loss_fn.pos_weight"));
    EXPECT_TRUE(has(rep, "pts_bbox_head.loss_pv_seg.loss_fn.pos_weight"));
    EXPECT_FALSE(has(rep, "pts_bbox_head.seg_head.0.weight"));
  }
  {
    const auto rc = load_experiment(cfg, {"model.aux_seg.bev=false", "model.aux_seg.pv=false",
                                          "loss.seg.enabled=false", "loss.pv_seg.enabled=false"});
    auto model = build(rc);
    EXPECT_FALSE(model->seg_head);
    const auto rep = convert_weights(sd, SourceFormat::kMapTRv2, rc.config.model, *model, {});
    EXPECT_TRUE(rep.problems.empty());
    EXPECT_TRUE(has(rep, "pts_bbox_head.seg_head.0.weight"));
    EXPECT_TRUE(has(rep, "pts_bbox_head.pv_seg_head.2.bias"));
    EXPECT_TRUE(has(rep, "pts_bbox_head.loss_seg.loss_fn.pos_weight"));
    EXPECT_EQ(rep.dropped.size(), 1u + 2u + 6u + 3u + 2u + 2u + 6u);
    sd["pts_bbox_head.seg_head_extra.weight"] = torch::zeros({1});
    DTCL_EXPECT_THROW_CONTAINS(
        convert_weights(sd, SourceFormat::kMapTRv2, rc.config.model, *model, {}),
        "unmapped source key pts_bbox_head.seg_head_extra.weight");
  }
}

// A small MapTR-like model and a source that fills it exactly (names from
// the table's inverse, MapTR's 4 level embeddings, the dropped code_weights):
// the canvas for the mismatch cases.
class WeightConvertErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    rc_ = load_experiment(
        test::source_dir() + "/configs/maptr_baseline_nusc.yaml",
        {"model.embed_dims=32", "model.backbone.depth=18", "model.backbone.base_width=8",
         "model.num_queries=5", "model.num_points_per_line=4", "model.num_decoder_layers=2",
         "model.view_transformer.gkt.ffn_dims=64", "model.decoder.ffn_dims=64", "data.bev_h=20",
         "data.bev_w=10", "data.num_points=4"});
    model_ = build(rc_);
    for (const auto& kv : model_->named_parameters(true)) add(kv.key(), kv.value());
    for (const auto& kv : model_->named_buffers(true)) add(kv.key(), kv.value());
    source_["pts_bbox_head.code_weights"] = torch::ones({4});
  }
  void add(const std::string& target, const torch::Tensor& t) {
    for (const auto& r : weight_rules(SourceFormat::kMapTR)) {
      if (auto s = invert_weight_rule(r, target)) {
        torch::Tensor v = t.detach().clone();
        if (r.transform == WeightTransform::kLeadingRows) v = torch::randn({4, t.size(1)});
        source_[*s] = v;
        return;
      }
    }
    ADD_FAILURE() << "no rule produces " << target;
  }
  ConvertReport convert(const std::vector<std::string>& allow = {}) {
    return convert_weights(source_, SourceFormat::kMapTR, rc_.config.model, *model_, allow,
                           "src.pth");
  }
  ResolvedConfig rc_;
  models::DTCLMapper model_{nullptr};
  std::map<std::string, torch::Tensor> source_;
};

TEST_F(WeightConvertErrors, CompleteSourceConverts) {
  const ConvertReport r = convert();
  EXPECT_TRUE(r.problems.empty());
  EXPECT_EQ(r.copied + 1, static_cast<int64_t>(source_.size()));
}

TEST_F(WeightConvertErrors, EachKindIsReportedByKeyName) {
  const std::string norm = "pts_bbox_head.transformer.decoder.layers.1.norms.0.weight";
  source_.erase(norm);
  source_["pts_bbox_head.transformer.decoder.layers.0.attentions.1.value_proj.weight"] =
      torch::zeros({32, 31});
  source_["pts_bbox_head.extra_head.weight"] = torch::zeros({3});
  source_["img_backbone.fc.weight"] = torch::zeros({10, 64});
  try {
    convert();
    FAIL() << "expected dtcl::Error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("src.pth"), std::string::npos) << m;
    EXPECT_NE(m.find("4 problem(s) converting with the maptr table"), std::string::npos) << m;
    EXPECT_NE(m.find("unfilled target decoder.layers.1.norm1.weight [32] (expected source key " +
                     norm + ")"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("shape mismatch: source pts_bbox_head.transformer.decoder.layers.0."
                     "attentions.1.value_proj.weight [32, 31] -> target "
                     "decoder.layers.0.cross_attn.value_proj.weight [32, 32]"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("unmapped source key pts_bbox_head.extra_head.weight [3]: no rule of the "
                     "maptr table matches it"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("unmapped source key img_backbone.fc.weight [10, 64]: its target "
                     "backbone.fc.weight is not in the model this config builds"),
              std::string::npos)
        << m;
  }
}

TEST_F(WeightConvertErrors, AllowMissingWaivesAndKeepsInitialValues) {
  const std::string norm = "pts_bbox_head.transformer.decoder.layers.1.norms.0.weight";
  source_.erase(norm);
  source_["img_backbone.fc.weight"] = torch::zeros({10, 64});
  const auto before =
      model_->decoder->layers[1]->as<models::MapDecoderLayerImpl>()->norm1->weight.clone();
  const ConvertReport r = convert({"img_backbone.fc.*", "decoder.layers.1.norm1.*"});
  EXPECT_TRUE(r.problems.empty());
  ASSERT_EQ(r.waived.size(), 2u);
  EXPECT_NE(r.waived[0].find("img_backbone.fc.weight"), std::string::npos);
  EXPECT_NE(r.waived[1].find("decoder.layers.1.norm1.weight"), std::string::npos);
  EXPECT_TRUE(torch::equal(
      model_->decoder->layers[1]->as<models::MapDecoderLayerImpl>()->norm1->weight, before));
  // A pattern that matches nothing waives nothing.
  source_.erase("img_backbone.fc.weight");
  DTCL_EXPECT_THROW_CONTAINS(convert({"nothing*"}),
                             "unfilled target decoder.layers.1.norm1.weight");
}

TEST(WeightConvert, GlobAndPatterns) {
  EXPECT_TRUE(glob_match("img_backbone.*", "img_backbone.conv1.weight"));
  EXPECT_TRUE(glob_match("*norms.?", "*norms.?"));
  EXPECT_TRUE(glob_match("*.bias", "a.b.bias"));
  EXPECT_FALSE(glob_match("*.bias", "a.b.weight"));
  EXPECT_TRUE(glob_match("a*b*c", "axxbyyc"));
  EXPECT_FALSE(glob_match("a*b*c", "axxbyy"));
  const WeightRule r{"x.{n}.y.{*}", "p.{n}.q.{*}", WeightTransform::kCopy, ""};
  EXPECT_EQ(match_weight_rule(r, "x.12.y.z.w").value(), "p.12.q.z.w");
  EXPECT_FALSE(match_weight_rule(r, "x.a.y.z").has_value());
  EXPECT_FALSE(match_weight_rule(r, "x.1.y.").has_value());
  EXPECT_EQ(invert_weight_rule(r, "p.3.q.bias").value(), "x.3.y.bias");
  DTCL_EXPECT_THROW_CONTAINS(parse_source_format("maptr3"), "expected maptr or maptrv2");
}

/// A zip archive whose data.pkl is `pickle`.
void write_raw_pickle(const std::string& path, const std::string& pickle) {
  caffe2::serialize::PyTorchStreamWriter w(path);
  w.writeRecord("data.pkl", pickle.data(), pickle.size());
  w.writeEndOfFile();
}

TEST(StateDictReader, RefusesGlobalsOutsideATensorStateDict) {
  const std::string dir = test::make_temp_dir("pickle_refuse");
  // {"a": os.system("true")} in protocol 2.
  static const char evil[] =
      "\x80\x02}q\x00X\x01\x00\x00\x00"
      "acos\nsystem\nq\x01X\x04\x00\x00\x00"
      "trueq\x02\x85q\x03Rq\x04s.";
  write_raw_pickle(dir + "/evil.pth", std::string(evil, sizeof(evil) - 1));
  DTCL_EXPECT_THROW_CONTAINS(models::read_state_dict(dir + "/evil.pth"),
                             "pickle global 'os.system' is not allowed");
  // An allowed name used in a way a state dict never does.
  static const char odd[] =
      "\x80\x02"
      "ctorch\nFloatStorage\n)R.";
  write_raw_pickle(dir + "/odd.pth", std::string(odd, sizeof(odd) - 1));
  DTCL_EXPECT_THROW_CONTAINS(models::read_state_dict(dir + "/odd.pth"),
                             "pickle REDUCE of 'torch.FloatStorage' is not part of a state dict");
}

TEST(StateDictReader, ReadsTheNestedMmcvLayout) {
  const std::string dir = test::make_temp_dir("pickle_nested");
  std::map<std::string, torch::Tensor> sd{{"a.weight", torch::arange(6.0).view({2, 3})},
                                          {"a.n", torch::tensor(int64_t{5})}};
  write_mmdet_checkpoint(dir + "/n.pth", sd);
  const auto got = models::read_state_dict(dir + "/n.pth");
  ASSERT_EQ(got.size(), 2u);
  EXPECT_TRUE(torch::equal(got.at("a.weight"), sd["a.weight"]));
  EXPECT_EQ(got.at("a.n").item<int64_t>(), 5);
}

}  // namespace
}  // namespace dtcl::weights
