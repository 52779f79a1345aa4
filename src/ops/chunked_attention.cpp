// Memory-efficient attention: checks, dispatch and the pure-ATen reference
// (the plain formula: the full score tensor, masked_fill, softmax, at::dropout,
// bmm; autograd differentiates it).
#include "ops/chunked_attention.h"

#include <ATen/ATen.h>

#include <limits>

#include "ops/detail/kernels.h"

namespace dtcl::ops {
namespace {

constexpr const char* kOp = "chunked_attention";

at::Tensor reference(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                     const at::Tensor& blocked, double dropout_p, bool training) {
  at::Tensor logits = at::bmm(q, k.transpose(1, 2));  // [BH, S_q, S_k]
  if (blocked.defined()) {
    logits.masked_fill_(blocked.dim() == 2 ? blocked.unsqueeze(0) : blocked,
                        -std::numeric_limits<double>::infinity());
  }
  const at::Tensor weights = at::dropout(at::softmax(logits, -1), dropout_p, training);
  return at::bmm(weights, v);
}

}  // namespace

at::Tensor chunked_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                             const at::Tensor& blocked, double dropout_p, bool training,
                             KernelImpl impl, AttentionBlocks blocks) {
  TORCH_CHECK(q.dim() == 3, kOp, ": expected q [BH, S_q, D], got ", q.sizes());
  TORCH_CHECK(at::isFloatingType(q.scalar_type()), kOp, ": expected floating q, got ",
              q.scalar_type());
  const int64_t BH = q.size(0), Sq = q.size(1), D = q.size(2);
  TORCH_CHECK(k.dim() == 3 && k.size(0) == BH && k.size(2) == D, kOp, ": expected k [", BH,
              ", S_k, ", D, "], got ", k.sizes());
  const int64_t Sk = k.size(1);
  TORCH_CHECK(v.dim() == 3 && v.size(0) == BH && v.size(1) == Sk, kOp, ": expected v [", BH, ", ",
              Sk, ", Dv], got ", v.sizes());
  TORCH_CHECK(k.scalar_type() == q.scalar_type() && v.scalar_type() == q.scalar_type(), kOp,
              ": expected one dtype for q, k and v, got ", q.scalar_type(), ", ", k.scalar_type(),
              ", ", v.scalar_type());
  TORCH_CHECK(k.device() == q.device() && v.device() == q.device(), kOp,
              ": expected q, k and v on one device");
  if (blocked.defined()) {
    TORCH_CHECK(blocked.scalar_type() == at::kBool, kOp, ": expected a bool mask, got ",
                blocked.scalar_type());
    const bool shared = blocked.sizes() == at::IntArrayRef({Sq, Sk});
    TORCH_CHECK(shared || blocked.sizes() == at::IntArrayRef({BH, Sq, Sk}), kOp,
                ": expected blocked [", Sq, ", ", Sk, "] or [", BH, ", ", Sq, ", ", Sk, "], got ",
                blocked.sizes());
    TORCH_CHECK(blocked.device() == q.device(), kOp, ": expected blocked on q's device");
  }
  TORCH_CHECK(dropout_p >= 0 && dropout_p < 1, kOp, ": expected dropout_p in [0, 1), got ",
              dropout_p);
  TORCH_CHECK(blocks.queries >= 0 && blocks.keys >= 0, kOp, ": expected block sizes >= 0, got (",
              blocks.queries, ", ", blocks.keys, ")");
  if (use_fast_kernel(impl, q, kOp)) {
    const double p = training ? dropout_p : 0.0;
    return detail::chunked_attention_fast(q, k, v, blocked, p, blocks.queries, blocks.keys);
  }
  return reference(q, k, v, blocked, dropout_p, training);
}

}  // namespace dtcl::ops
