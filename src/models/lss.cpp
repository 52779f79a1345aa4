#include "models/lss.h"

#include <cmath>

#include "data/model_data_spec.h"
#include "models/blocks.h"
#include "models/resnet.h"
#include "ops/bev_pool.h"

namespace dtcl::models {

namespace nn = torch::nn;

AsppImpl::AsppImpl(int64_t in, int64_t mid) {
  branches = register_module("branches", nn::ModuleList());
  for (int64_t rate : {1, 6, 12, 18}) {
    const int64_t k = rate == 1 ? 1 : 3;
    branches->push_back(nn::Sequential(
        nn::Conv2d(
            nn::Conv2dOptions(in, mid, k).padding(rate == 1 ? 0 : rate).dilation(rate).bias(false)),
        nn::BatchNorm2d(mid), nn::ReLU()));
  }
  pool =
      register_module("pool", nn::Sequential(nn::AdaptiveAvgPool2d(nn::AdaptiveAvgPool2dOptions(1)),
                                             nn::Conv2d(nn::Conv2dOptions(in, mid, 1).bias(false)),
                                             nn::BatchNorm2d(mid), nn::ReLU()));
  project = register_module(
      "project", nn::Sequential(nn::Conv2d(nn::Conv2dOptions(5 * mid, in, 1).bias(false)),
                                nn::BatchNorm2d(in), nn::ReLU()));
}

torch::Tensor AsppImpl::forward(const torch::Tensor& x) {
  std::vector<torch::Tensor> outs;
  for (const auto& b : *branches) outs.push_back(b->as<nn::SequentialImpl>()->forward(x));
  outs.push_back(pool->forward(x).expand({-1, -1, x.size(2), x.size(3)}));
  return project->forward(torch::cat(outs, 1));
}

namespace {
nn::Sequential se_gate(int64_t c) {
  return nn::Sequential(nn::Conv2d(nn::Conv2dOptions(c, c, 1)), nn::ReLU(),
                        nn::Conv2d(nn::Conv2dOptions(c, c, 1)), nn::Sigmoid());
}
nn::Sequential cam_mlp(int64_t mid) {
  return nn::Sequential(Linear(22, mid), nn::ReLU(), Linear(mid, mid));
}
}  // namespace

DepthNetImpl::DepthNetImpl(int64_t in, int64_t mid, int64_t context, int64_t depth,
                           int64_t aspp_mid) {
  reduce = register_module("reduce", conv_bn_relu(in, mid, 3));
  cam_bn = register_module("cam_bn", nn::BatchNorm1d(22));
  depth_mlp = register_module("depth_mlp", cam_mlp(mid));
  context_mlp = register_module("context_mlp", cam_mlp(mid));
  depth_se = register_module("depth_se", se_gate(mid));
  context_se = register_module("context_se", se_gate(mid));
  context_conv = register_module("context_conv", nn::Conv2d(nn::Conv2dOptions(mid, context, 1)));
  depth_blocks = register_module("depth_blocks", nn::Sequential());
  for (int i = 0; i < 3; ++i) depth_blocks->push_back(ResNetBlock(mid, mid, 1, false));
  aspp = register_module("aspp", Aspp(mid, aspp_mid));
  depth_conv = register_module("depth_conv", nn::Conv2d(nn::Conv2dOptions(mid, depth, 1)));
}

std::pair<torch::Tensor, torch::Tensor> DepthNetImpl::forward(const torch::Tensor& x,
                                                              const torch::Tensor& cam) {
  auto y = reduce->forward(x);
  auto c = cam_bn(cam);
  auto ctx_gate = context_se->forward(context_mlp->forward(c).unsqueeze(-1).unsqueeze(-1));
  auto dep_gate = depth_se->forward(depth_mlp->forward(c).unsqueeze(-1).unsqueeze(-1));
  auto context = context_conv(y * ctx_gate);
  auto d = depth_blocks->forward(y * dep_gate);
  d = depth_conv(aspp(d));
  return {d, context};
}

torch::Tensor lss_camera_vector(const torch::Tensor& K, const torch::Tensor& aug,
                                const torch::Tensor& cam2model) {
  using torch::indexing::Slice;
  const int64_t M = K.size(0) * K.size(1);
  auto k = K.reshape({M, 3, 3});
  auto a = aug.reshape({M, 4, 4});
  auto c = cam2model.reshape({M, 4, 4});
  return torch::cat({k.index({Slice(), 0, 0}).unsqueeze(1), k.index({Slice(), 1, 1}).unsqueeze(1),
                     k.index({Slice(), 0, 2}).unsqueeze(1), k.index({Slice(), 1, 2}).unsqueeze(1),
                     a.index({Slice(), Slice(0, 2), Slice(0, 2)}).reshape({M, 4}),
                     a.index({Slice(), Slice(0, 2), 3}),
                     c.index({Slice(), Slice(0, 3), Slice()}).reshape({M, 12})},
                    1);
}

namespace {

/// The frustum's pixel grid × depths, (u, v, d) at [D, h, w, 3]: h × w
/// pixels spread over the img_h × img_w input, d from `depths` [D].
torch::Tensor frustum_grid(const torch::Tensor& depths, int64_t h, int64_t w, int64_t img_h,
                           int64_t img_w) {
  auto o = depths.options();
  const int64_t D = depths.size(0);
  auto xs =
      torch::linspace(0, static_cast<double>(img_w - 1), w, o).view({1, 1, w}).expand({D, h, w});
  auto ys =
      torch::linspace(0, static_cast<double>(img_h - 1), h, o).view({1, h, 1}).expand({D, h, w});
  auto ds = depths.view({D, 1, 1}).expand({D, h, w});
  return torch::stack({xs, ys, ds}, -1);
}

/// (u, v, d) → (u·d, v·d, d) along dimension `dim`.
torch::Tensor scale_by_depth(const torch::Tensor& uvd, int64_t dim) {
  return torch::cat({uvd.narrow(dim, 0, 2) * uvd.narrow(dim, 2, 1), uvd.narrow(dim, 2, 1)}, dim);
}

}  // namespace

torch::Tensor lss_frustum_points(const torch::Tensor& K, const torch::Tensor& cam2model,
                                 const torch::Tensor& depths, int64_t h, int64_t w, int64_t img_h,
                                 int64_t img_w) {
  auto o = depths.options();
  const int64_t D = depths.size(0), B = K.size(0), N = K.size(1);
  auto pix = scale_by_depth(frustum_grid(depths, h, w, img_h, img_w), 3);  // [D, h, w, 3]
  auto kinv = torch::inverse(K.to(o));                                     // [B, N, 3, 3]
  auto rot = torch::matmul(cam2model.to(o).narrow(2, 0, 3).narrow(3, 0, 3), kinv);
  auto trans = cam2model.to(o).narrow(2, 0, 3).select(3, 3);  // [B, N, 3]
  auto pts =
      torch::matmul(rot.view({B, N, 1, 1, 1, 3, 3}), pix.view({1, 1, D, h, w, 3, 1})).squeeze(-1);
  return pts + trans.view({B, N, 1, 1, 1, 3});
}

torch::Tensor lss_frustum_points_maptrv2(const torch::Tensor& K, const torch::Tensor& img_aug,
                                         const torch::Tensor& cam2ego,
                                         const torch::Tensor& model2ego,
                                         const torch::Tensor& depths, int64_t h, int64_t w,
                                         int64_t img_h, int64_t img_w) {
  auto o = depths.options();
  const int64_t D = depths.size(0), B = K.size(0), N = K.size(1);
  TORCH_CHECK(K.dim() == 4 && K.size(2) == 3 && K.size(3) == 3, "Lss: expected cam_intrinsics ",
              "[B, N, 3, 3], got ", K.sizes());
  TORCH_CHECK(img_aug.sizes() == torch::IntArrayRef({B, N, 4, 4}) &&
                  cam2ego.sizes() == torch::IntArrayRef({B, N, 4, 4}),
              "Lss: expected img_aug and cam2ego [", B, ", ", N, ", 4, 4], got ", img_aug.sizes(),
              " and ", cam2ego.sizes());
  TORCH_CHECK(model2ego.sizes() == torch::IntArrayRef({B, 4, 4}), "Lss: expected model2ego [", B,
              ", 4, 4], got ", model2ego.sizes());
  auto frustum = frustum_grid(depths, h, w, img_h, img_w);  // [D, h, w, 3]
  auto aug = img_aug.to(o), c2e = cam2ego.to(o), m2e = model2ego.to(o);
  auto post_rot = aug.narrow(2, 0, 3).narrow(3, 0, 3);
  auto post_trans = aug.narrow(2, 0, 3).select(3, 3);  // [B, N, 3]
  // Undo the image augmentation: [B, N, D, h, w, 3, 1].
  auto pts = frustum.view({1, 1, D, h, w, 3}) - post_trans.view({B, N, 1, 1, 1, 3});
  pts = torch::matmul(torch::inverse(post_rot).view({B, N, 1, 1, 1, 3, 3}), pts.unsqueeze(-1));
  pts = scale_by_depth(pts, 5);
  // Camera → ego with the static extrinsics.
  auto combine = torch::matmul(c2e.narrow(2, 0, 3).narrow(3, 0, 3), torch::inverse(K.to(o)));
  pts = torch::matmul(combine.view({B, N, 1, 1, 1, 3, 3}), pts).squeeze(-1);
  pts = pts + c2e.narrow(2, 0, 3).select(3, 3).view({B, N, 1, 1, 1, 3});
  // Ego → model frame (lidar) at the key frame.
  pts = pts - m2e.narrow(1, 0, 3).select(2, 3).view({B, 1, 1, 1, 1, 3});
  auto m2e_rot = m2e.narrow(1, 0, 3).narrow(2, 0, 3);
  return torch::matmul(torch::inverse(m2e_rot).view({B, 1, 1, 1, 1, 3, 3}), pts.unsqueeze(-1))
      .squeeze(-1);
}

torch::Tensor lss_voxel_index(const torch::Tensor& pts, const torch::Tensor& lo,
                              const torch::Tensor& cell, bool truncate) {
  auto scaled = (pts - lo) / cell;
  return (truncate ? torch::trunc(scaled) : torch::floor(scaled)).to(torch::kLong);
}

LssImpl::LssImpl(const LssOptions& o) : options_(o) {
  const auto& db = o.dbound();
  num_bins_ = static_cast<int64_t>(std::llround((db[1] - db[0]) / db[2]));
  const int64_t C = o.embed_dims();
  depthnet = register_module("depthnet", DepthNet(C, C, C, num_bins_, o.aspp_mid()));
  downsample = register_module("downsample", conv_bn_relu(C, C, 3, 1));
  append_modules(downsample, conv_bn_relu(C, C, 3, o.downsample()));
  append_modules(downsample, conv_bn_relu(C, C, 3, 1));
}

LssOutput LssImpl::forward(const torch::Tensor& feats, const LssCameraInputs& cams, int64_t img_h,
                           int64_t img_w) {
  const auto& o = options_;
  TORCH_CHECK(feats.dim() == 5 && feats.size(2) == o.embed_dims(), "Lss: expected feats [B, N, ",
              o.embed_dims(), ", h, w], got ", feats.sizes());
  const int64_t B = feats.size(0), N = feats.size(1);
  const int64_t h = feats.size(3), w = feats.size(4), D = num_bins_;
  const bool v2 = o.geometry() == LssGeometry::kMapTRv2;
  TORCH_CHECK(cams.img_aug.defined(), "Lss: expected img_aug [B, N, 4, 4], got undefined");
  if (v2) {
    TORCH_CHECK(cams.cam_intrinsics.defined() && cams.cam2ego.defined() && cams.model2ego.defined(),
                "Lss: lss.geometry maptrv2 expects cam_intrinsics, cam2ego and model2ego, got",
                cams.cam_intrinsics.defined() ? "" : " no cam_intrinsics",
                cams.cam2ego.defined() ? "" : " no cam2ego",
                cams.model2ego.defined() ? "" : " no model2ego");
  } else {
    TORCH_CHECK(cams.intrinsics.defined() && cams.cam2model.defined(),
                "Lss: lss.geometry model_frame expects intrinsics and cam2model");
  }
  auto cam = (v2 ? lss_camera_vector(cams.cam_intrinsics, cams.img_aug, cams.cam2ego)
                 : lss_camera_vector(cams.intrinsics, cams.img_aug, cams.cam2model))
                 .to(feats.options());
  auto [depth_logits, context] = depthnet(feats.flatten(0, 1), cam);
  auto depth = torch::softmax(depth_logits, 1);  // [BN, D, h, w]
  auto depths = torch::arange(o.dbound()[0], o.dbound()[1] - 1e-6, o.dbound()[2], feats.options())
                    .narrow(0, 0, D);
  auto pts = v2 ? lss_frustum_points_maptrv2(cams.cam_intrinsics, cams.img_aug, cams.cam2ego,
                                             cams.model2ego, depths, h, w, img_h, img_w)
                : lss_frustum_points(cams.intrinsics, cams.cam2model, depths, h, w, img_h, img_w);
  const auto& pc = o.pc_range();
  const int64_t nx = o.bev_w() * o.downsample(), ny = o.bev_h() * o.downsample();
  auto lo = torch::tensor({pc[0], pc[1], o.z_range()[0]}, pts.options());
  auto cell =
      torch::tensor({(pc[2] - pc[0]) / static_cast<double>(nx),
                     (pc[3] - pc[1]) / static_cast<double>(ny), o.z_range()[1] - o.z_range()[0]},
                    pts.options());
  auto vox = lss_voxel_index(pts, lo, cell, o.truncate_voxel_index()).view({B, N * D * h * w, 3});
  auto bidx = torch::arange(B, vox.options()).view({B, 1, 1}).expand({B, N * D * h * w, 1});
  auto coords = torch::cat({vox, bidx}, -1).view({-1, 4});
  ops::BevPoolGrid grid{B, 1, nx, ny};
  // Lift (depth ⊗ context) and splat in one op, without the [BN·D·h·w, C]
  // lifted tensor.
  auto pooled = ops::bev_pool_depth(depth, context, coords, grid, o.impl());  // [B, C, 1, X, Y]
  auto bev = pooled.squeeze(2).transpose(2, 3).contiguous();                  // [B, C, Y, X]
  LssOutput out;
  out.bev = downsample->forward(bev);
  out.depth = depth.view({B, N, D, h, w});
  return out;
}

LssOptions LssOptions::from(const LssConfig& l, int64_t embed_dims,
                            const data::ModelDataSpec& data) {
  return LssOptions(embed_dims, data.bev_h, data.bev_w, data.pc_range)
      .dbound(l.dbound)
      .z_range(l.z_range)
      .downsample(l.downsample)
      .aspp_mid(l.aspp_mid)
      .truncate_voxel_index(l.voxel_trunc)
      .geometry(l.geometry);
}

}  // namespace dtcl::models
