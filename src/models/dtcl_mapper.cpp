#include "models/dtcl_mapper.h"

#include <algorithm>

#include "core/error.h"
#include "core/geometry/range2d.h"
#include "models/autocast_scope.h"

namespace dtcl::models {

namespace nn = torch::nn;

// The order of the register_module calls is the order of the parameters
// (checkpoints, optimiser groups) and of the seeded initialisation: the
// modules are built in this one visible sequence.
DTCLMapperImpl::DTCLMapperImpl(const DTCLMapperOptions& options) : options_(options) {
  const ModelConfig& m = options.model();
  const data::ModelDataSpec& d = options.data();
  TORCH_CHECK(d.pc_range.size() == 4, "DTCLMapper: expected pc_range of 4 values");
  backbone = register_module("backbone", ResNet(ResNetOptions::from(m.backbone)));
  neck = register_module(
      "neck", Fpn(FpnOptions(backbone->out_channels(), m.embed_dims).num_outs(m.fpn_out_levels)));
  register_view_transformer();
  if (m.fusion.kind != TemporalFusionKind::kNone) {
    fusion = register_module(
        "fusion", TemporalFusion(TemporalFusionOptions::from(m.fusion, m.embed_dims, d)));
  }
  register_queries();
  decoder = register_module("decoder", MapDecoder(MapDecoderOptions::from(m, d.num_classes)));
  // Registered last, so that switching them on leaves the parameter order
  // and the seeded initialisation of every other module unchanged.
  if (m.aux_seg.bev) {
    seg_head =
        register_module("seg_head", SegHead(SegHeadOptions(m.embed_dims, m.aux_seg.classes)));
  }
  if (m.aux_seg.pv) {
    pv_seg_head =
        register_module("pv_seg_head", SegHead(SegHeadOptions(m.embed_dims, m.aux_seg.classes)));
  }
}

void DTCLMapperImpl::register_view_transformer() {
  const ModelConfig& m = options_.model();
  const ViewTransformerConfig& vt = m.view_transformer;
  const data::ModelDataSpec& d = options_.data();
  const int64_t C = m.embed_dims, levels = m.fpn_out_levels;
  switch (vt.kind) {
    case ViewTransformerKind::kLss:
      lss = register_module("lss", Lss(LssOptions::from(vt.lss, C, d)));
      break;
    case ViewTransformerKind::kGkt:
      encoder = register_module(
          "encoder", BevFormerEncoder(BevFormerEncoderOptions::from(vt.gkt, C, levels, d)));
      break;
    case ViewTransformerKind::kBevFormer:
      encoder = register_module(
          "encoder", BevFormerEncoder(BevFormerEncoderOptions::from(vt.bevformer, C, levels, d)));
      break;
  }
}

void DTCLMapperImpl::register_queries() {
  const ModelConfig& m = options_.model();
  const int64_t C = m.embed_dims, P = m.num_points_per_line;
  const int64_t I = m.num_queries + m.hybrid.num_queries;
  if (m.vppsm.enabled) {
    vppsm = register_module("vppsm", Vppsm(VppsmOptions::from(m, options_.data().num_classes)));
    query_embedding = register_module("query_embedding", nn::Embedding(I * P, C));
    return;
  }
  instance_embedding = register_module("instance_embedding", nn::Embedding(I, 2 * C));
  pts_embedding = register_module("pts_embedding", nn::Embedding(P, 2 * C));
  reference_points = register_module("reference_points", Linear(C, 2));
  torch::NoGradGuard ng;
  nn::init::xavier_uniform_(reference_points->weight);
  nn::init::zeros_(reference_points->bias);
}

MapPredictions DTCLMapperImpl::forward(const CameraInputs& frame, const ForwardOptions& opts) {
  const ModelConfig& m = options_.model();
  const ops::ConvAlgorithmScope conv_algorithm(opts.conv_algorithm);
  const auto& images = frame.images;
  TORCH_CHECK(images.defined() && images.dim() == 5 && images.size(2) == 3,
              "DTCLMapper: expected images [B, N, 3, H, W], got ",
              images.defined() ? images.sizes() : c10::IntArrayRef{});
  const int64_t B = images.size(0), N = images.size(1), img_h = images.size(3),
                img_w = images.size(4);
  const int64_t C = m.embed_dims, P = m.num_points_per_line, Q = m.num_queries;
  const int64_t Hb = options_.data().bev_h, Wb = options_.data().bev_w;

  // GridMask: one draw for every camera of every sample (MapTR masks the
  // [B·N, C, H, W] stack at once), in training only.
  at::Tensor flat = images.flatten(0, 1);
  if (m.grid_mask.enabled && is_training()) {
    std::mt19937_64 rng(opts.augment_seed);
    flat = apply_grid_mask(flat, rng, GridMaskOptions::from(m.grid_mask));
  }
  MapPredictions out;
  if (opts.keep_backbone_input) out.backbone_images = flat.detach().view_as(images);
  std::vector<torch::Tensor> feats;
  {
    const AutocastScope amp(flat.device(), opts.autocast_backbone);
    feats = neck->forward(backbone->forward(flat));
  }
  if (opts.autocast_backbone) {
    for (auto& f : feats) f = f.to(torch::kFloat);
  }
  for (auto& f : feats) f = f.view({B, N, C, f.size(2), f.size(3)});

  torch::Tensor bev;  // [B, C, H, W]
  if (lss) {
    const LssCameraInputs cams{frame.intrinsics,     frame.cam2model, frame.img_aug,
                               frame.cam_intrinsics, frame.cam2ego,   frame.model2ego};
    auto l = lss->forward(feats[0], cams, img_h, img_w);
    bev = l.bev;
    out.depth = l.depth;
  } else {
    auto tokens = encoder->forward(feats, frame.model2img, img_h, img_w, frame.can_bus);
    bev = tokens.transpose(1, 2).reshape({B, C, Hb, Wb});
  }
  if (fusion) bev = fusion->forward(bev, opts.prev_bev, opts.prev2current);
  out.bev = bev;
  // MapTRv2's auxiliary heads feed only their losses: training mode only.
  if (is_training() && seg_head) out.seg = seg_head(bev);
  if (is_training() && pv_seg_head) {
    const auto& last = feats.back();  // MapTRv2 reads mlvl_feats[-1]
    out.pv_seg =
        pv_seg_head(last.flatten(0, 1)).view({B, N, m.aux_seg.classes, last.size(3), last.size(4)});
  }

  const bool o2m =
      m.hybrid.num_queries > 0 && (opts.one_to_many < 0 ? is_training() : opts.one_to_many > 0);
  const int64_t I = Q + (o2m ? m.hybrid.num_queries : 0);
  torch::Tensor query, query_pos, ref;
  if (vppsm) {
    auto v = vppsm->forward(bev, options_.data().pc_range, o2m);
    out.instance_maps = v.instance_maps;
    out.semantic_logits = v.semantic_logits;
    if (m.vppsm.weight_module) out.weighted_instance_maps = v.o2o.scores;
    query_pos = v.o2o.query_pos;
    ref = v.o2o.reference_points;
    out.vppsm_indices = v.o2o.indices;
    out.vppsm_reference_points = v.o2o.reference_points;
    if (o2m) {
      query_pos = torch::cat({query_pos, v.o2m.query_pos}, 1);
      ref = torch::cat({ref, v.o2m.reference_points}, 1);
      out.o2m_instance_maps = v.o2m_instance_maps;
      if (m.vppsm.weight_module) out.o2m_weighted_instance_maps = v.o2m.scores;
    }
    query = query_embedding->weight.narrow(0, 0, I * P).unsqueeze(0).expand({B, -1, -1});
  } else {
    auto inst = instance_embedding->weight.narrow(0, 0, I);
    auto q = (inst.unsqueeze(1) + pts_embedding->weight.unsqueeze(0)).reshape({I * P, 2 * C});
    query_pos = q.narrow(1, 0, C).unsqueeze(0).expand({B, -1, -1});
    query = q.narrow(1, C, C).unsqueeze(0).expand({B, -1, -1});
    ref = torch::sigmoid(reference_points(query_pos));
  }
  auto dec = decoder->forward(query, query_pos, ref, bev.flatten(2).transpose(1, 2), Hb, Wb,
                              QueryGroups{Q, I});
  out.cls_logits = dec.cls_logits.narrow(2, 0, Q);
  out.points = dec.points.narrow(2, 0, Q);
  out.embeddings = dec.embeddings;
  if (o2m) {
    out.o2m_cls_logits = dec.cls_logits.narrow(2, Q, I - Q);
    out.o2m_points = dec.points.narrow(2, Q, I - Q);
  }
  return out;
}

DTCLMapper build_model(const ModelConfig& model, const data::ModelDataSpec& data) {
  const int64_t cells = data.bev_h * data.bev_w;
  DTCL_CHECK(model.num_points_per_line <= cells, ErrorKind::kConfig, "model.num_points_per_line",
             "must be <= the BEV cells (data.bev_h x data.bev_w = ", cells,
             ") for the VPPSM top-k, got ", model.num_points_per_line);
  return DTCLMapper(DTCLMapperOptions(model, data));
}

std::pair<int64_t, int64_t> count_parameters(const torch::nn::Module& m) {
  int64_t all = 0, trainable = 0;
  for (const auto& p : m.parameters()) {
    all += p.numel();
    if (p.requires_grad()) trainable += p.numel();
  }
  return {all, trainable};
}

std::vector<std::vector<ScoredInstance>> decode_predictions(const MapPredictions& pred,
                                                            const std::vector<double>& pc,
                                                            int64_t max_instances) {
  TORCH_CHECK(pred.cls_logits.dim() == 4 && pred.points.dim() == 5,
              "decode_predictions: expected cls_logits [L, B, Q, C] and points [L, B, Q, P, 2]");
  auto logits = pred.cls_logits[-1].detach().to(torch::kCPU, torch::kDouble);  // [B, Q, C]
  auto pts = pred.points[-1].detach().to(torch::kCPU, torch::kDouble);         // [B, Q, P, 2]
  const int64_t B = logits.size(0), Q = logits.size(1), C = logits.size(2), P = pts.size(2);
  const int64_t k = std::min(max_instances, Q * C);
  const Range2d range = Range2d::from_pc_range(pc);
  std::vector<std::vector<ScoredInstance>> out(B);
  for (int64_t b = 0; b < B; ++b) {
    auto [scores, idx] = torch::sigmoid(logits[b]).flatten().topk(k);
    const auto pts_b = pts[b].contiguous();
    auto s = scores.accessor<double, 1>();
    auto id = idx.accessor<int64_t, 1>();
    auto p = pts_b.accessor<double, 3>();
    for (int64_t i = 0; i < k; ++i) {
      ScoredInstance inst;
      inst.label = static_cast<int>(id[i] % C);
      inst.score = s[i];
      const int64_t q = id[i] / C;
      for (int64_t j = 0; j < P; ++j) {
        Point2 pt;
        pt.x = range.from_u(p[q][j][0]);
        pt.y = range.from_v(p[q][j][1]);
        inst.points.push_back(pt);
      }
      out[b].push_back(std::move(inst));
    }
  }
  return out;
}

}  // namespace dtcl::models
