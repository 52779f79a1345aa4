#include "losses/aifcl_loss.h"

#include <algorithm>
#include <numeric>

namespace dtcl::losses {
namespace {

// Indices (into the sample's instances) of class c, best score first, at most n.
std::vector<int64_t> best_of_class(const AifclInstances& s, int64_t c, int64_t n) {
  std::vector<int64_t> idx;
  if (s.size() == 0) return idx;
  const auto labels = s.labels.cpu();
  const auto cost = s.cost.cpu().to(at::kDouble);
  const auto* l = labels.data_ptr<int64_t>();
  const auto* k = cost.data_ptr<double>();
  for (int64_t i = 0; i < s.size(); ++i) {
    if (l[i] == c) idx.push_back(i);
  }
  // Stable: equal costs keep query order, so the choice is deterministic.
  std::stable_sort(idx.begin(), idx.end(), [&](int64_t a, int64_t b) { return k[a] < k[b]; });
  if (static_cast<int64_t>(idx.size()) > n) idx.resize(static_cast<size_t>(n));
  return idx;
}

at::Tensor take(const at::Tensor& t, const std::vector<int64_t>& idx) {
  const auto i = at::tensor(idx, at::kLong).to(t.device());
  return t.index_select(0, i);
}

// History centres [n, 2] in the current frame: R·c + t of one SE(2) [3, 3].
at::Tensor move_centres(const at::Tensor& centres, const at::Tensor& se2) {
  const auto r = se2.slice(0, 0, 2).slice(1, 0, 2);
  const auto t = se2.slice(0, 0, 2).select(1, 2);
  return at::matmul(centres.to(at::kFloat), r.t()) + t;
}

}  // namespace

AifclInputs merge_history_frames(const std::vector<AifclInputs>& frames,
                                 const at::Tensor& history2current_se2) {
  TORCH_CHECK(!frames.empty(), "merge_history_frames: no frames");
  const auto se2 = history2current_se2.detach().to(at::kCPU, at::kFloat);
  TORCH_CHECK(se2.dim() == 4 && se2.size(1) >= static_cast<int64_t>(frames.size()),
              "merge_history_frames: expected history2current_se2 [B, >= ", frames.size(),
              ", 3, 3], got ", se2.sizes());
  const size_t b_size = frames[0].size();
  AifclInputs out(b_size);
  for (size_t b = 0; b < b_size; ++b) {
    std::vector<at::Tensor> labels, cost, emb, centres;
    for (size_t k = 0; k < frames.size(); ++k) {
      TORCH_CHECK(frames[k].size() == b_size, "merge_history_frames: frame ", k, " has ",
                  frames[k].size(), " samples, expected ", b_size);
      const AifclInstances& s = frames[k][b];
      if (s.size() == 0) continue;
      labels.push_back(s.labels);
      cost.push_back(s.cost);
      emb.push_back(s.embeddings);
      centres.push_back(
          move_centres(s.centres, se2[static_cast<int64_t>(b)][static_cast<int64_t>(k)]));
    }
    if (labels.empty()) continue;
    out[b] = {at::cat(labels), at::cat(cost), at::cat(emb), at::cat(centres)};
  }
  return out;
}

AifclInputs aifcl_instances(const at::Tensor& points, const at::Tensor& embeddings,
                            const std::vector<Match>& matches,
                            const std::vector<NormalizedTargets>& targets, const Range2d& range) {
  TORCH_CHECK(points.dim() == 4 && embeddings.dim() == 3 && points.size(0) == embeddings.size(0) &&
                  points.size(1) == embeddings.size(1),
              "aifcl_instances: expected points [B, Q, P, 2] and embeddings [B, Q, D], got ",
              points.sizes(), " and ", embeddings.sizes());
  TORCH_CHECK(static_cast<int64_t>(matches.size()) == points.size(0) &&
                  static_cast<int64_t>(targets.size()) == points.size(0),
              "aifcl_instances: expected ", points.size(0), " matches and targets");
  AifclInputs out;
  for (int64_t b = 0; b < points.size(0); ++b) {
    const Match& m = matches[static_cast<size_t>(b)];
    AifclInstances s;
    const auto dev = embeddings.device();
    const auto qi = m.pred_idx.defined() ? m.pred_idx.to(dev) : at::zeros({0}, at::kLong);
    s.labels = m.size() ? targets[static_cast<size_t>(b)].labels.cpu().index_select(0, m.gt_idx)
                        : at::zeros({0}, at::kLong);
    s.cost = m.size() ? m.cost.cpu() : at::zeros({0});
    s.embeddings = embeddings[b].index_select(0, qi);
    // Box centre (middle of the min/max box) of the denormalised points.
    const auto pm =
        denormalize_points(points[b].detach().index_select(0, qi.to(points.device())), range);
    s.centres = m.size() ? ((std::get<0>(pm.min(1)) + std::get<0>(pm.max(1))) * 0.5).cpu()
                         : at::zeros({0, 2});
    out.push_back(std::move(s));
  }
  return out;
}

at::Tensor aifcl_loss(const AifclInputs& cur, const AifclInputs& hist,
                      const at::Tensor& history2current_se2, int64_t num_classes,
                      const AifclOptions& opt, AifclMemory* memory, AifclTrace* trace) {
  const auto b_size = static_cast<int64_t>(cur.size());
  TORCH_CHECK(static_cast<int64_t>(hist.size()) == b_size, "aifcl_loss: expected ", b_size,
              " history samples, got ", hist.size());
  TORCH_CHECK(history2current_se2.dim() == 3 && history2current_se2.size(0) == b_size &&
                  history2current_se2.size(1) == 3 && history2current_se2.size(2) == 3,
              "aifcl_loss: expected history2current_se2 [", b_size, ", 3, 3], got ",
              history2current_se2.sizes());
  TORCH_CHECK(!opt.memory_bank || memory != nullptr,
              "aifcl_loss: memory_bank is on but no AifclMemory was given");
  const auto se2 = history2current_se2.detach().to(at::kCPU, at::kFloat);
  if (trace != nullptr && memory != nullptr) {
    for (const auto& t : memory->bank)
      trace->bank_before.push_back(t.defined() ? t.detach().cpu() : t);
  }
  at::Tensor total;
  std::vector<std::vector<at::Tensor>> next_bank(static_cast<size_t>(num_classes));
  for (int64_t b = 0; b < b_size; ++b) {
    const auto& c_s = cur[static_cast<size_t>(b)];
    const auto& h_s = hist[static_cast<size_t>(b)];
    if (!total.defined() && c_s.embeddings.defined()) total = c_s.embeddings.sum() * 0.0;
    if (c_s.size() == 0) continue;
    // History centres in the current frame: R·c + t.
    at::Tensor h_centres;
    if (h_s.size() > 0) h_centres = move_centres(h_s.centres, se2[b]);
    const auto h_labels = h_s.size() > 0 ? h_s.labels.cpu() : at::zeros({0}, at::kLong);
    std::vector<at::Tensor> logits;  // v·k⁻ − v·k⁺, all classes of this sample
    for (int64_t c = 0; c < num_classes; ++c) {
      const auto v_idx = best_of_class(c_s, c, opt.max_v);
      if (v_idx.empty()) continue;
      next_bank[static_cast<size_t>(c)].push_back(take(c_s.embeddings, v_idx).detach());
      if (h_s.size() == 0) continue;
      // Negatives: best-scored current instances of every other label.
      std::vector<at::Tensor> negs;
      for (int64_t o = 0; o < num_classes; ++o) {
        if (o == c) continue;
        const auto n_idx = best_of_class(c_s, o, opt.num_negatives);
        if (!n_idx.empty()) negs.push_back(take(c_s.embeddings, n_idx).detach());
        if (trace != nullptr)
          for (int64_t i : n_idx) trace->negatives.push_back({b, c, o, 0, i});
        if (opt.memory_bank && static_cast<int64_t>(memory->bank.size()) > o &&
            memory->bank[static_cast<size_t>(o)].defined() &&
            memory->bank[static_cast<size_t>(o)].numel() > 0) {
          negs.push_back(memory->bank[static_cast<size_t>(o)].to(c_s.embeddings.device()));
          if (trace != nullptr)
            for (int64_t i = 0; i < memory->bank[static_cast<size_t>(o)].size(0); ++i)
              trace->negatives.push_back({b, c, o, 1, i});
        }
      }
      if (negs.empty()) continue;
      const auto neg = at::cat(negs);  // [N, D]
      const auto same = (h_labels == c).nonzero().squeeze(1);
      if (same.numel() == 0) continue;
      const auto cand = h_centres.index_select(0, same);  // [H_c, 2]
      for (int64_t vi : v_idx) {
        const auto d = (cand - c_s.centres[vi].to(at::kFloat)).pow(2).sum(1).sqrt();
        const auto [dmin, arg] = d.min(0);
        if (dmin.item<double>() > opt.radius) continue;  // no history match
        const int64_t h_idx = same[arg.item<int64_t>()].item<int64_t>();
        if (trace != nullptr) trace->pairs.push_back({b, c, vi, h_idx});
        const auto v = c_s.embeddings[vi];
        const auto pos = h_s.embeddings[h_idx].detach().to(v.device(), v.scalar_type());
        logits.push_back(at::matmul(neg, v) - at::dot(v, pos));
      }
    }
    if (logits.empty()) continue;
    // log(1 + Σ exp(z)) = softplus(logsumexp(z)), stable for any z.
    const auto lse = at::logsumexp(at::cat(logits), 0);
    total = total + at::softplus(lse);
  }
  if (opt.memory_bank) {
    memory->bank.resize(static_cast<size_t>(num_classes));
    for (int64_t c = 0; c < num_classes; ++c) {
      // Classes without candidates keep their stored embeddings.
      if (!next_bank[static_cast<size_t>(c)].empty()) {
        memory->bank[static_cast<size_t>(c)] = at::cat(next_bank[static_cast<size_t>(c)]);
      }
    }
  }
  if (!total.defined()) return at::zeros({});
  return total / static_cast<double>(std::max<int64_t>(b_size, 1));
}

}  // namespace dtcl::losses
