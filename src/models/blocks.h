// Small building blocks shared by the encoder, decoder, VPPSM and heads:
// FFN, MLP, inverse sigmoid, a short-row softmax, the sinusoidal point encoding, learned BEV
// positional encoding, a conv-BN-ReLU helper and the xavier init pass.
//
//   auto ffn = Ffn(FfnOptions(256, 512).dropout(0.1));
//   auto y = ffn->forward(x);                 // x + FFN(x), [.., 256]
#pragma once

#include <torch/torch.h>

#include <vector>

#include "models/dropout.h"
#include "models/linear.h"

namespace dtcl::models {

/// log(x / (1 - x)) with x clamped to [0, 1] and both sides to ≥ eps
/// (mmdet's inverse_sigmoid, model.md §4.1).
torch::Tensor inverse_sigmoid(const torch::Tensor& x, double eps = 1e-5);

/// softmax over the last dimension. A short last dimension (≤ 32: the
/// attention weights over a few sampling points) is moved to the front
/// first, where ATen's kernel vectorises across the rows instead of within
/// one short row: 5× faster at [.., 4] on this CPU, equal to float32
/// rounding (docs/kernels.md). Longer ones go straight to torch::softmax.
torch::Tensor softmax_last(const torch::Tensor& x);

/// Interleaved sin/cos encoding of normalised 2-D points (model.md §5.4):
/// pts float [..., 2] (u, v) → [..., 2·num_feats] = concat(enc(v), enc(u)),
/// enc_i(c) = sin/cos(2π·c / 10000^(2⌊i/2⌋/num_feats)) (even i sin, odd cos).
torch::Tensor sine_point_encoding(const torch::Tensor& pts, int64_t num_feats);

struct FfnOptions {
  FfnOptions(int64_t dims, int64_t hidden) : dims_(dims), hidden_(hidden) {}
  TORCH_ARG(int64_t, dims);
  TORCH_ARG(int64_t, hidden);
  TORCH_ARG(double, dropout) = 0.0;
};

/// mmcv FFN: x + Dropout(Linear(Dropout(ReLU(Linear(x))))).
class FfnImpl : public torch::nn::Module {
 public:
  explicit FfnImpl(const FfnOptions& options);
  torch::Tensor forward(const torch::Tensor& x);
  Linear fc1{nullptr}, fc2{nullptr};
  Dropout drop{nullptr};
};
TORCH_MODULE(Ffn);

struct MlpOptions {
  explicit MlpOptions(std::vector<int64_t> dims) : dims_(std::move(dims)) {}
  /// Layer widths, input first: {256, 256, 2} = Linear-ReLU-Linear.
  TORCH_ARG(std::vector<int64_t>, dims);
  /// LayerNorm after every hidden Linear (MapTR's cls branch).
  TORCH_ARG(bool, layer_norm) = false;
  /// ReLU after the last Linear as well.
  TORCH_ARG(bool, final_relu) = false;
};

/// Linear [-LN] -ReLU ... Linear.
class MlpImpl : public torch::nn::Module {
 public:
  explicit MlpImpl(const MlpOptions& options);
  torch::Tensor forward(torch::Tensor x);
  torch::nn::Sequential seq{nullptr};
  /// The last Linear (for bias init).
  Linear last{nullptr};
};
TORCH_MODULE(Mlp);

/// mmdet LearnedPositionalEncoding: pos[i, j] = concat(col_embed[j],
/// row_embed[i]) → float [C, H, W] with C = 2·num_feats.
class LearnedPositionalEncodingImpl : public torch::nn::Module {
 public:
  LearnedPositionalEncodingImpl(int64_t num_feats, int64_t rows, int64_t cols);
  /// → float [rows·cols, 2·num_feats], row-major (row 0 first).
  torch::Tensor forward();
  torch::nn::Embedding row_embed{nullptr}, col_embed{nullptr};
};
TORCH_MODULE(LearnedPositionalEncoding);

/// Conv2d(k, stride, pad = k/2, no bias) → BN → ReLU.
torch::nn::Sequential conv_bn_relu(int64_t in, int64_t out, int64_t k, int64_t stride = 1);

/// Appends the modules of `src` to `dst` (both stay valid; `src` is taken by
/// value so a temporary holder outlives the copy).
void append_modules(torch::nn::Sequential& dst, torch::nn::Sequential src);

/// Xavier-uniform on every ≥ 2-D parameter of `m` (biases untouched), as
/// MapTR's transformer init_weights does before the attention modules re-run
/// their own init.
void xavier_init_all(torch::nn::Module& m);

}  // namespace dtcl::models
