#include "predict/stream.h"

#include "core/stopwatch.h"
#include "data/batch_device.h"
#include "data/loader/batch_prefetch.h"
#include "models/eval_mode_scope.h"
#include "predict/stream_order.h"

namespace dtcl::predict {
namespace {

Pose3 model2global(const data::FrameInfo& f) { return f.ego2global * f.model2ego; }

// The SE(2) matrix of `p` as float32 [1, 3, 3], rounded as data::collate
// rounds history2current_se2.
torch::Tensor se2_tensor(const Pose3& p) {
  const Eigen::Matrix3d m = Pose2::from_pose3(p).matrix();
  torch::Tensor t = torch::empty({1, 3, 3}, torch::kFloat);
  float* d = t.data_ptr<float>();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) d[3 * r + c] = static_cast<float>(m(r, c));
  }
  return t;
}

}  // namespace

models::ForwardOptions stream_forward_options(const StreamState& state,
                                              const data::FrameInfo& frame,
                                              const c10::Device& device) {
  models::ForwardOptions fo;
  if (!state.bev.defined() || state.scene != frame.scene) return fo;
  // prev → current = global → current · prev → global, the product the
  // readers form for a sample's history2current.
  const Pose3 prev2current = model2global(frame).inverse() * state.model2global;
  fo.prev_bev = state.bev;
  fo.prev2current = se2_tensor(prev2current).to(device);
  return fo;
}

models::MapPredictions stream_step(models::DTCLMapper& model, const data::FrameBatch& inputs,
                                   const data::FrameInfo& frame, StreamState& state) {
  TORCH_CHECK(inputs.images.defined() && inputs.images.size(0) == 1,
              "stream_step: expected one frame (images [1, N, 3, H, W])");
  const bool fusion = model->options().model().fusion.kind != models::TemporalFusionKind::kNone;
  const models::ForwardOptions fo = stream_forward_options(state, frame, inputs.images.device());
  models::MapPredictions pred = model->forward(inputs, fo);
  state.scene = frame.scene;
  state.model2global = model2global(frame);
  state.bev = fusion ? pred.bev.detach() : at::Tensor();
  return pred;
}

SplitPredictions predict_stream(models::DTCLMapper& model, const data::Dataset& ds,
                                const data::DataConfig& data, const c10::Device& device,
                                int64_t max_instances) {
  const torch::NoGradGuard no_grad;
  const models::EvalModeScope eval_mode(*model);
  std::vector<data::Sample> samples(ds.size());
  std::vector<StreamKey> keys(ds.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    samples[i] = ds.sample(i);
    keys[i] = {samples[i].current.scene, samples[i].current.timestamp_us};
  }
  const std::vector<size_t> order = stream_order(keys);
  // The next frame is collated while the model runs on this one.
  data::BatchPrefetch<size_t> ahead([&](const size_t& pos) {
    const size_t i = order[pos];
    return collate_inputs({samples[i]}, {i}, data, /*with_history=*/false, c10::kCPU);
  });
  SplitPredictions out;
  StreamState state;
  for (size_t pos = 0; pos < order.size(); ++pos) {
    const data::Batch batch = data::to_device(ahead.get(pos), device);
    if (pos + 1 < order.size()) ahead.prefetch(pos + 1);
    const data::Sample& s = samples[order[pos]];
    const Stopwatch forward_time;
    const models::MapPredictions pred = stream_step(model, batch.current, s.current, state);
    auto maps = models::decode_predictions(pred, data.pc_range, max_instances);
    out.forward_seconds += forward_time.seconds();
    append_prediction(out, s, std::move(maps[0]));
  }
  return out;
}

}  // namespace dtcl::predict
