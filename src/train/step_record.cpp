#include "train/step_record.h"

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "weights/maptr_weight_map.h"
#include "weights/weight_convert.h"
#include "writers/npy_writer.h"

namespace dtcl::train {
namespace {

std::string dtype_name(const at::Tensor& t) {
  switch (t.scalar_type()) {
    case at::kFloat: return "float32";
    case at::kDouble: return "float64";
    case at::kLong: return "int64";
    case at::kInt: return "int32";
    case at::kByte: return "uint8";
    case at::kBool: return "bool";
    default: return std::string(c10::toString(t.scalar_type()));
  }
}

/// [N, 4, 4] with each K [N, 3, 3] in the top-left block, as MapTRv2's
/// camera_intrinsics.
at::Tensor intrinsics4(const at::Tensor& k3) {
  auto k = at::eye(4, k3.options().dtype(at::kDouble)).repeat({k3.size(0), 1, 1});
  k.narrow(-2, 0, 3).narrow(-1, 0, 3).copy_(k3);
  return k;
}

/// (query, ordering) of each of the `g` GT rows under `m`; -1 where a GT
/// instance is unmatched (more instances than queries).
at::Tensor assignment_rows(const losses::Match& m, int64_t g) {
  auto a = at::full({g, 2}, -1, at::kLong);
  if (m.size() == 0) return a;
  a.index_put_({m.gt_idx.cpu(), at::tensor(int64_t{0})}, m.pred_idx.cpu());
  a.index_put_({m.gt_idx.cpu(), at::tensor(int64_t{1})}, m.ordering.cpu());
  return a;
}

/// MapTR's checkpoint names follow MapTRv2's table for the LSS encoder and
/// the decoupled decoder, MapTR's otherwise.
weights::SourceFormat naming_format(const models::ModelConfig& m) {
  return m.view_transformer.kind == models::ViewTransformerKind::kLss ||
                 m.decoder.decoupled_self_attention
             ? weights::SourceFormat::kMapTRv2
             : weights::SourceFormat::kMapTR;
}

}  // namespace

StepRecorder::StepRecorder(std::string dir, const ExperimentConfig& cfg, std::string config_hash)
    : dir_(std::move(dir)), cfg_(cfg), config_hash_(std::move(config_hash)) {
  io::make_dirs(dir_ + "/grad/ours");
}

void StepRecorder::write(const std::string& name, const at::Tensor& t, const std::string& what) {
  const auto c = t.detach().cpu().contiguous();
  writers::write_npy(dir_ + "/" + name, c);
  files_[name] = {{"shape", c.sizes().vec()}, {"dtype", dtype_name(c)}, {"what", what}};
}

void StepRecorder::keep_pred(const std::string& name, const at::Tensor& t, int64_t batch_dim,
                             const std::string& what) {
  if (!t.defined()) return;
  const auto c = t.detach().cpu();
  preds_[name].push_back(c.is_floating_point() ? c.to(at::kFloat) : c);
  pred_what_[name] = what;
  pred_batch_dim_[name] = batch_dim;
}

void StepRecorder::add_forward(const data::Batch& batch, const models::MapPredictions& pred,
                               const std::vector<models::MapPredictions>& history,
                               const losses::CriterionOutput& out) {
  const auto& f = batch.current;
  const auto& tg = f.targets;
  const int64_t B = batch.batch_size();
  DTCL_CHECK(pred.backbone_images.defined(), ErrorKind::kRuntime, "--dump-step",
             "the forward kept no backbone input");
  const bool lss = cfg_.model.view_transformer.kind == models::ViewTransformerKind::kLss;
  const int64_t s0 = num_samples();
  for (int64_t b = 0; b < B; ++b) {
    const std::string s = "s" + std::to_string(s0 + b) + "_";
    tokens_.push_back(f.tokens.at(static_cast<size_t>(b)));
    write(s + "img.npy", pred.backbone_images[b].to(at::kFloat),
          "the images the backbone receives: scaled, padded, photometric jitter, normalised, "
          "GridMask");
    write(s + "lidar2img.npy", f.model2img[b].to(at::kDouble),
          "model frame -> pixels of the padded image (img_metas lidar2img)");
    write(s + "can_bus.npy", f.can_bus[b].to(at::kDouble),
          "img_metas can_bus as the head reads it");
    if (lss) {
      write(s + "camera2ego.npy", f.cam2ego[b].to(at::kDouble), "static camera -> ego");
      write(s + "camera_intrinsics.npy", intrinsics4(f.cam_intrinsics[b]),
            "intrinsics at the original resolution, 4x4");
      write(s + "img_aug_matrix.npy", f.img_aug[b].to(at::kDouble),
            "original pixels -> network input pixels");
      write(s + "lidar2ego.npy", f.model2ego[b].to(at::kDouble), "model frame -> ego");
    }
    const auto labels = tg.labels.at(static_cast<size_t>(b)).to(at::kLong);
    const int64_t G = labels.size(0);
    write(s + "gt_labels.npy", labels, "class index of each GT instance");
    const auto& verts = tg.polyline_vertices.at(static_cast<size_t>(b));
    const auto starts = tg.polyline_starts.at(static_cast<size_t>(b)).cpu();
    for (int64_t g = 0; g < G; ++g) {
      const int64_t a = starts[g].item<int64_t>(), e = starts[g + 1].item<int64_t>();
      write(s + "gt_pts_" + std::to_string(g) + ".npy", verts.narrow(0, a, e - a),
            "GT instance polyline in the model frame, clipped to the range, before sampling");
    }
    write(s + "gt_shifts.npy", tg.points.at(static_cast<size_t>(b)).to(at::kFloat),
          "the GT orderings the loss used, metres, padded with -10000");
    for (size_t l = 0; l < out.matches.size(); ++l) {
      write("assign_l" + std::to_string(l) + "_" + s.substr(0, s.size() - 1) + ".npy",
            assignment_rows(out.matches[l][static_cast<size_t>(b)], G),
            "(query, ordering) matched to each GT instance; ordering = row of gt_shifts");
    }
    for (size_t l = 0; l < out.o2m_matches.size(); ++l) {
      const int64_t rows = G * cfg_.loss.one2many.repeats;
      write("assign_one2many_l" + std::to_string(l) + "_" + s.substr(0, s.size() - 1) + ".npy",
            assignment_rows(out.o2m_matches[l][static_cast<size_t>(b)], rows),
            "(one-to-many query, ordering) matched to each repeated GT instance r*G + g");
    }
  }
  keep_pred("pred_cls", pred.cls_logits, 1, "class logits of every decoder layer [L, B, Q, C]");
  keep_pred("pred_pts", pred.points, 1,
            "points of every decoder layer, normalised to [0, 1] over the range");
  keep_pred("pred_cls_one2many", pred.o2m_cls_logits, 1, "one-to-many class logits [L, B, Q', C]");
  keep_pred("pred_pts_one2many", pred.o2m_points, 1, "one-to-many points, normalised");
  keep_pred("pred_depth", pred.depth, 0, "LSS depth distribution [B, N, D, h, w]");
  keep_pred("dtcl_embeddings", pred.embeddings, 0,
            "AIFCL instance embeddings of the last layer [B, Q, D]");
  keep_pred("dtcl_instance_maps", pred.instance_maps, 0, "VPPSM instance maps");
  keep_pred("dtcl_semantic_logits", pred.semantic_logits, 0, "VPPSM semantic logits");
  for (size_t k = 0; k < history.size(); ++k) {
    const std::string h = "dtcl_history" + std::to_string(k) + "_";
    keep_pred(h + "cls", history[k].cls_logits[-1], 0,
              "history frame k: last-layer logits (no grad)");
    keep_pred(h + "pts", history[k].points[-1], 0,
              "history frame k: last-layer points, normalised");
    keep_pred(h + "embeddings", history[k].embeddings, 0, "history frame k: AIFCL embeddings");
  }
  keep_pred("dtcl_history2current_se2", batch.history2current_se2, 0,
            "SE(2) of each history model frame into the current one [B, K, 3, 3]");
  add_dtcl_terms(pred, out, s0);
  num_pos_ = out.norm.num_pos;
}

void StepRecorder::add_dtcl_terms(const models::MapPredictions& pred,
                                  const losses::CriterionOutput& out, int64_t s0) {
  const auto& r = out.record;
  if (pred.vppsm_indices.defined()) {
    keep_pred("dtcl_vppsm_indices", pred.vppsm_indices.to(at::kLong), 0,
              "VPPSM: flat BEV cell (row * W + col) of each one-to-one point query [B, Q, P]");
    keep_pred("dtcl_vppsm_reference_points", pred.vppsm_reference_points, 0,
              "VPPSM: normalised (u, v) reference point of each point query [B, Q*P, 2]");
    if (pred.weighted_instance_maps.defined()) {
      const auto w = pred.weighted_instance_maps.detach().flatten(2);  // [B, Q, H*W]
      keep_pred("dtcl_vppsm_weights",
                w.gather(2, pred.vppsm_indices.flatten(1, 2).view({w.size(0), w.size(1), -1})), 0,
                "VPPSM: H_w(Map_inst) at each selected cell, the weight top-k ranked [B, Q, P]");
    }
  }
  auto instances = [&](const losses::AifclInputs& in, const std::string& tag,
                       const std::string& what) {
    for (size_t b = 0; b < in.size(); ++b) {
      const std::string p =
          "dtcl_aifcl_" + tag + "_s" + std::to_string(s0 + static_cast<int64_t>(b)) + "_";
      const auto& x = in[b];
      if (x.size() == 0) continue;
      write(p + "labels.npy", x.labels.to(at::kLong), what + ": class of the matched GT");
      write(p + "cost.npy", x.cost.to(at::kFloat), what + ": matching cost (lower = better score)");
      write(p + "embeddings.npy", x.embeddings.to(at::kFloat), what + ": instance embedding");
      write(p + "centres.npy", x.centres.to(at::kFloat),
            what + ": box centre, metres, current frame");
    }
  };
  instances(r.aifcl_current, "current", "AIFCL current instance");
  instances(r.aifcl_history, "history", "AIFCL history instance");
  const auto& t = r.aifcl_trace;
  if (!t.pairs.empty() || !t.negatives.empty()) {
    auto rows = [&](const auto& v, int64_t width) {
      auto a = at::empty({static_cast<int64_t>(v.size()), width}, at::kLong);
      for (size_t i = 0; i < v.size(); ++i)
        for (int64_t j = 0; j < width; ++j)
          a[static_cast<int64_t>(i)][j] = v[i][static_cast<size_t>(j)] + (j == 0 ? s0 : 0);
      return a;
    };
    write(
        "dtcl_aifcl_pairs_from_s" + std::to_string(s0) + ".npy", rows(t.pairs, 4),
        "AIFCL anchors: (sample, class, v row of current instances, k+ row of history instances)");
    write("dtcl_aifcl_negatives_from_s" + std::to_string(s0) + ".npy", rows(t.negatives, 5),
          "AIFCL negatives: (sample, class, label, source 0 current / 1 memory bank, row)");
    for (size_t c = 0; c < t.bank_before.size(); ++c) {
      if (t.bank_before[c].defined() && t.bank_before[c].numel() > 0)
        write("dtcl_aifcl_bank_c" + std::to_string(c) + ".npy", t.bank_before[c].to(at::kFloat),
              "AIFCL memory bank of class c as the step found it");
    }
  }
  if (r.mcl_current.defined()) {
    keep_pred("dtcl_mcl_current", r.mcl_current, 0,
              "MCL: the current frame's class occupancy [B, C, H, W]");
    for (size_t k = 0; k < r.mcl_history.size(); ++k) {
      keep_pred("dtcl_mcl_history" + std::to_string(k), r.mcl_history[k], 0,
                "MCL: history frame k's occupancy warped into the current frame [B, C, H, W]");
      keep_pred("dtcl_mcl_valid" + std::to_string(k), r.mcl_valid[k], 0,
                "MCL: cells whose source lies on history frame k's canvas [B, 1, H, W]");
    }
  }
}

void StepRecorder::add_gradients(torch::nn::Module& model) {
  const auto& rules = weights::weight_rules(naming_format(cfg_.model));
  auto source_of =
      [&](const std::string& ours) -> std::pair<const weights::WeightRule*, std::string> {
    for (const auto& r : rules) {
      if (r.transform == weights::WeightTransform::kDrop) continue;
      if (auto s = weights::invert_weight_rule(r, ours)) return {&r, *s};
    }
    return {nullptr, ""};
  };
  const torch::NoGradGuard no_grad;
  for (const auto& item : model.named_parameters()) {
    const auto& p = item.value();
    if (!p.requires_grad()) continue;  // frozen by the config: no file
    const auto g = p.grad().defined() ? p.grad().detach() : torch::zeros_like(p);
    const auto [rule, key] = source_of(item.key());
    if (rule == nullptr) {
      write("grad/ours/" + item.key() + ".npy", g.to(at::kFloat),
            "gradient of a parameter MapTR does not have");
    } else {
      write("grad/" + key + ".npy", weights::to_source_layout(*rule, g, cfg_.model).to(at::kFloat),
            "gradient of the step's total loss before clipping, MapTR's layout");
    }
  }
  // A conv bias MapTR keeps before a BatchNorm (ours folds it into the
  // BatchNorm's statistics) has no parameter of ours: its gradient is 0.
  for (const auto& item : model.named_buffers()) {
    const auto [rule, key] = source_of(item.key());
    if (rule != nullptr && rule->transform == weights::WeightTransform::kConvBiasIntoBn) {
      write("grad/" + key + ".npy", torch::zeros_like(item.value()).to(at::kFloat),
            "gradient of a conv bias before a BatchNorm: none of ours (zeros)");
    }
  }
}

void StepRecorder::finish(const std::vector<std::string>& term_names,
                          const std::vector<double>& terms, double total) {
  for (const auto& [name, parts] : preds_) {
    write(name + ".npy", at::cat(parts, pred_batch_dim_[name]), pred_what_[name]);
  }
  nlohmann::json t = nlohmann::json::object();
  for (size_t k = 0; k < term_names.size(); ++k) {
    t[term_names[k]] = terms[k];
    // MapTR's box terms have weight 0 in every MapTR config: listed as 0 so
    // the record carries each of MapTR's keys.
    const std::string& n = term_names[k];
    for (const char* base : {"loss_cls", "loss_cls_one2many"}) {
      const std::string b(base);
      if (n.size() >= b.size() && n.compare(n.size() - b.size(), b.size(), b) == 0) {
        const std::string prefix = n.substr(0, n.size() - b.size());
        const std::string suffix = b.substr(std::string("loss_cls").size());
        t[prefix + "loss_bbox" + suffix] = 0.0;
        t[prefix + "loss_iou" + suffix] = 0.0;
      }
    }
  }
  nlohmann::json index = {{"format", "dtcl-step-1"}, {"config_hash", config_hash_},
                          {"samples", tokens_},      {"terms", t},
                          {"num_pos", num_pos_},     {"total", total},
                          {"files", files_}};
  io::write_file_atomic(dir_ + "/index.json", index.dump(2) + "\n");
}

}  // namespace dtcl::train
