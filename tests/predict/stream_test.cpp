// Streaming inference (predict/stream.h): the streaming order, a model
// without fusion giving predict_split's predictions, and a temporal-fusion
// model whose second frame equals the history unroll with one history frame
// while a scene start carries nothing.
#include <gtest/gtest.h>

#include "data/dataset_factory.h"
#include "data/model_data_spec.h"
#include "models/history_unroll.h"
#include "predict/predict.h"
#include "predict/stream.h"
#include "predict/stream_order.h"
#include "synth_test_options.h"
#include "train/experiment_config.h"

namespace dtcl::predict {
namespace {

// Three scenes of two key frames: train = the first two scenes.
const std::string& world() { return test::synth_world("stream_ds", 3, 2, 0); }

train::ExperimentConfig tiny_config(std::vector<std::string> extra = {}) {
  std::vector<std::string> sets{"data.batch_size=1", "model.num_queries=8", "data.image_scale=0.25",
                                "model.embed_dims=32"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  return train::load_experiment(world() + "/config.yaml", sets).config;
}

models::DTCLMapper tiny_model(const train::ExperimentConfig& cfg) {
  torch::manual_seed(7);
  auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
  model->eval();
  return model;
}

data::FrameBatch inputs_of(const data::Sample& s, size_t id, const data::DataConfig& d) {
  return collate_inputs({s}, {id}, d, /*with_history=*/false, torch::kCPU).current;
}

void expect_same_outputs(const models::MapPredictions& a, const models::MapPredictions& b,
                         const char* what) {
  EXPECT_TRUE(torch::allclose(a.cls_logits, b.cls_logits, 1e-5, 1e-6)) << what;
  EXPECT_TRUE(torch::allclose(a.points, b.points, 1e-5, 1e-6)) << what;
  EXPECT_TRUE(torch::allclose(a.bev, b.bev, 1e-5, 1e-6)) << what;
}

TEST(StreamOrder, ScenesInFirstSeenOrderFramesByTimestamp) {
  const std::vector<StreamKey> keys{{"b", 30}, {"a", 20}, {"b", 10}, {"a", 5},
                                    {"c", 0},  {"b", 20}, {"a", 20}};
  // b first seen first; inside b 10 < 20 < 30; a's two 20s keep input order.
  EXPECT_EQ(stream_order(keys), (std::vector<size_t>{2, 5, 0, 3, 1, 6, 4}));
  EXPECT_TRUE(stream_order({}).empty());
}

TEST(Stream, WithoutFusionTheFramesGetPredictSplitsPredictions) {
  const train::ExperimentConfig cfg = tiny_config();
  auto model = tiny_model(cfg);
  const auto ds = data::make_dataset(cfg.data, cfg.data.train_split);
  const SplitPredictions split = predict_split(model, *ds, cfg.data, torch::kCPU);
  const SplitPredictions streamed = predict_stream(model, *ds, cfg.data, torch::kCPU);
  ASSERT_EQ(streamed.tokens.size(), 4u);
  // The readers list a scene's frames in time order: the same order.
  EXPECT_EQ(streamed.tokens, split.tokens);
  for (size_t i = 0; i < split.tokens.size(); ++i) {
    ASSERT_EQ(streamed.preds[i].size(), split.preds[i].size()) << i;
    for (size_t k = 0; k < split.preds[i].size(); ++k) {
      EXPECT_EQ(streamed.preds[i][k].label, split.preds[i][k].label);
      EXPECT_EQ(streamed.preds[i][k].score, split.preds[i][k].score);
      EXPECT_EQ(streamed.preds[i][k].points, split.preds[i][k].points);
    }
    EXPECT_EQ(streamed.frames[i].scene, split.frames[i].scene);
    EXPECT_EQ(streamed.gts[i].size(), split.gts[i].size());
  }
  EXPECT_GT(streamed.forward_seconds, 0.0);
}

TEST(Stream, FusionCarriesItsOwnBevAndResetsAtASceneStart) {
  const train::ExperimentConfig cfg = tiny_config({"model.fusion.kind=gru"});
  auto model = tiny_model(cfg);
  const auto ds = data::make_dataset(cfg.data, cfg.data.train_split);
  ASSERT_EQ(ds->size(), 4u);
  std::vector<data::Sample> s;
  for (size_t i = 0; i < 3; ++i) s.push_back(ds->sample(i));
  ASSERT_EQ(s[1].current.scene, s[0].current.scene);
  ASSERT_NE(s[2].current.scene, s[1].current.scene);
  torch::NoGradGuard no_grad;
  StreamState state;
  // The first frame: nothing carried, the plain forward.
  EXPECT_FALSE(stream_forward_options(state, s[0].current, torch::kCPU).prev_bev.defined());
  const data::FrameBatch f0 = inputs_of(s[0], 0, cfg.data);
  expect_same_outputs(stream_step(model, f0, s[0].current, state), model->forward(f0), "frame 0");
  ASSERT_TRUE(state.bev.defined());
  // The second frame: the history unroll with one history frame (the
  // first, recomputed from its images) on the same inputs.
  const data::Batch with_history = collate_inputs({s[1]}, {1}, cfg.data, true, torch::kCPU);
  ASSERT_EQ(with_history.history.size(), 1u);
  const models::ForwardOptions fo = stream_forward_options(state, s[1].current, torch::kCPU);
  EXPECT_TRUE(torch::equal(fo.prev2current, with_history.history2current_se2.select(1, 0)));
  const models::MapPredictions ref = models::forward_with_history(model, with_history, nullptr);
  const data::FrameBatch f1 = inputs_of(s[1], 1, cfg.data);
  const models::MapPredictions p1 = stream_step(model, f1, s[1].current, state);
  expect_same_outputs(p1, ref, "frame 1");
  // The carried BEV matters: without it the frame comes out otherwise.
  EXPECT_FALSE(torch::allclose(p1.cls_logits, model->forward(f1).cls_logits, 1e-3, 1e-4));
  // A scene start after a streamed frame carries nothing.
  EXPECT_FALSE(stream_forward_options(state, s[2].current, torch::kCPU).prev_bev.defined());
  const data::FrameBatch f2 = inputs_of(s[2], 2, cfg.data);
  expect_same_outputs(stream_step(model, f2, s[2].current, state), model->forward(f2),
                      "next scene");

  // The whole split streamed: its second frame is the unroll's prediction.
  const SplitPredictions streamed = predict_stream(model, *ds, cfg.data, torch::kCPU);
  ASSERT_EQ(streamed.tokens.at(1), s[1].current.token);
  const auto decoded = models::decode_predictions(ref, cfg.data.pc_range);
  ASSERT_EQ(streamed.preds[1].size(), decoded[0].size());
  for (size_t k = 0; k < decoded[0].size(); ++k) {
    EXPECT_EQ(streamed.preds[1][k].label, decoded[0][k].label);
    EXPECT_NEAR(streamed.preds[1][k].score, decoded[0][k].score, 1e-5);
  }
}

}  // namespace
}  // namespace dtcl::predict
