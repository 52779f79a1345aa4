#include "models/blocks.h"

#include <cmath>

#include "models/conv2d.h"

namespace dtcl::models {

namespace nn = torch::nn;

torch::Tensor softmax_last(const torch::Tensor& x) {
  const int64_t d = x.dim() > 0 ? x.size(-1) : 0;
  if (d == 0 || d > 32 || x.numel() == 0) return torch::softmax(x, -1);
  return torch::softmax(x.reshape({-1, d}).t().contiguous(), 0).t().reshape(x.sizes());
}

torch::Tensor inverse_sigmoid(const torch::Tensor& x, double eps) {
  auto c = x.clamp(0.0, 1.0);
  return torch::log(c.clamp_min(eps) / (1.0 - c).clamp_min(eps));
}

torch::Tensor sine_point_encoding(const torch::Tensor& pts, int64_t num_feats) {
  TORCH_CHECK(pts.size(-1) == 2, "sine_point_encoding: expected [..., 2], got ", pts.sizes());
  auto i = torch::arange(num_feats, pts.options());
  auto dim_t = torch::pow(10000.0, 2.0 * torch::floor(i / 2) / static_cast<double>(num_feats));
  const double scale = 2.0 * M_PI;
  auto enc = [&](const torch::Tensor& c) {
    auto v = c.unsqueeze(-1) * scale / dim_t;  // [..., F]
    auto even =
        v.index({torch::indexing::Ellipsis, torch::indexing::Slice(0, c10::nullopt, 2)}).sin();
    auto odd =
        v.index({torch::indexing::Ellipsis, torch::indexing::Slice(1, c10::nullopt, 2)}).cos();
    // Interleave: [s0, c1, s2, c3, ...].
    return torch::stack({even, odd}, -1).flatten(-2);
  };
  auto u = pts.select(-1, 0), v = pts.select(-1, 1);
  return torch::cat({enc(v), enc(u)}, -1);
}

FfnImpl::FfnImpl(const FfnOptions& o) {
  fc1 = register_module("fc1", Linear(o.dims(), o.hidden()));
  fc2 = register_module("fc2", Linear(o.hidden(), o.dims()));
  drop = register_module("drop", Dropout(o.dropout()));
}

torch::Tensor FfnImpl::forward(const torch::Tensor& x) {
  return x + drop(fc2(drop(torch::relu(fc1(x)))));
}

MlpImpl::MlpImpl(const MlpOptions& o) {
  TORCH_CHECK(o.dims().size() >= 2, "Mlp: expected at least 2 widths");
  seq = register_module("seq", nn::Sequential());
  for (size_t i = 0; i + 1 < o.dims().size(); ++i) {
    Linear lin(o.dims()[i], o.dims()[i + 1]);
    seq->push_back(lin);
    const bool hidden = i + 2 < o.dims().size();
    if (hidden && o.layer_norm())
      seq->push_back(nn::LayerNorm(nn::LayerNormOptions({o.dims()[i + 1]})));
    if (hidden || o.final_relu()) seq->push_back(nn::ReLU());
    last = lin;
  }
}

torch::Tensor MlpImpl::forward(torch::Tensor x) { return seq->forward(x); }

LearnedPositionalEncodingImpl::LearnedPositionalEncodingImpl(int64_t num_feats, int64_t rows,
                                                             int64_t cols) {
  row_embed = register_module("row_embed", nn::Embedding(rows, num_feats));
  col_embed = register_module("col_embed", nn::Embedding(cols, num_feats));
  // mmdet init: uniform [0, 1).
  nn::init::uniform_(row_embed->weight);
  nn::init::uniform_(col_embed->weight);
}

torch::Tensor LearnedPositionalEncodingImpl::forward() {
  const int64_t h = row_embed->weight.size(0), w = col_embed->weight.size(0);
  auto col = col_embed->weight.unsqueeze(0).expand({h, w, -1});
  auto row = row_embed->weight.unsqueeze(1).expand({h, w, -1});
  return torch::cat({col, row}, -1).reshape({h * w, -1});
}

void append_modules(nn::Sequential& dst, nn::Sequential src) {
  for (const auto& m : *src) dst->push_back(m);
}

nn::Sequential conv_bn_relu(int64_t in, int64_t out, int64_t k, int64_t stride) {
  return nn::Sequential(
      Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(k / 2).bias(false)),
      nn::BatchNorm2d(out), nn::ReLU());
}

void xavier_init_all(nn::Module& m) {
  torch::NoGradGuard ng;
  for (auto& p : m.parameters()) {
    if (p.dim() >= 2) nn::init::xavier_uniform_(p);
  }
}

}  // namespace dtcl::models
