#include "models/history_unroll.h"

#include "models/eval_mode_scope.h"

namespace dtcl::models {

MapPredictions forward_with_history(DTCLMapper& model, const data::Batch& batch,
                                    std::vector<MapPredictions>* history_out,
                                    const ForwardOptions& current_opts) {
  const bool fusion = model->options().model().fusion.kind != TemporalFusionKind::kNone;
  const int64_t K = static_cast<int64_t>(batch.history.size());
  if (history_out != nullptr) history_out->assign(static_cast<size_t>(K), {});
  ForwardOptions fo = current_opts;
  if (K == 0 || (!fusion && history_out == nullptr)) return model->forward(batch.current, fo);
  MapPredictions prev;
  {
    // History frames are inputs, not training samples: eval mode (no
    // dropout, BatchNorm on its running statistics, which stay unchanged),
    // no gradient, no one-to-many queries.
    const EvalModeScope eval_mode(*model);
    const torch::NoGradGuard no_grad;
    for (int64_t k = K - 1; k >= 0; --k) {
      ForwardOptions hfo;
      hfo.one_to_many = 0;
      hfo.autocast_backbone = current_opts.autocast_backbone;  // MapTR's fp16 covers them too
      hfo.conv_algorithm = current_opts.conv_algorithm;
      if (fusion && prev.bev.defined() && batch.history2current_se2.defined()) {
        // history[k+1] → history[k] = (history[k] → current)⁻¹ · (history[k+1] → current).
        auto a = batch.history2current_se2.select(1, k);
        auto b = batch.history2current_se2.select(1, k + 1);
        hfo.prev_bev = prev.bev;
        hfo.prev2current = torch::matmul(torch::inverse(a), b);
      }
      prev = model->forward(batch.history[static_cast<size_t>(k)], hfo);
      if (history_out != nullptr) (*history_out)[static_cast<size_t>(k)] = prev;
    }
  }
  if (fusion && prev.bev.defined() && batch.history2current_se2.defined()) {
    fo.prev_bev = prev.bev.detach();
    fo.prev2current = batch.history2current_se2.select(1, 0);
  }
  return model->forward(batch.current, fo);
}

}  // namespace dtcl::models
