// Batched small-matrix products: checks, the BLAS fast path (one sgemm per
// matrix, matrices spread over the intra-op threads) and the ATen reference.
#include "ops/batched_gemm.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <ATen/record_function.h>

#include <climits>

extern "C" {
// Fortran BLAS (OpenBLAS at run time: the libblas.so.3 libtorch loads).
void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
            const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
            const float* beta, float* c, const int* ldc);
}

namespace dtcl::ops {
namespace {

constexpr const char* kOp = "batched_gemm";

/// Rows of a matrix stored with a unit last stride: the leading dimension
/// BLAS needs, or 0 when the layout is not of that form.
int64_t leading_dim(const at::Tensor& t) {
  if (t.stride(2) != 1 && t.size(2) > 1) return 0;
  return std::max<int64_t>({t.stride(1), t.size(2), 1});
}

/// `t` itself when BLAS can read it in place, else a contiguous copy.
at::Tensor blas_readable(const at::Tensor& t) { return leading_dim(t) > 0 ? t : t.contiguous(); }

bool fits_int(const at::Tensor& t) {
  return t.size(1) <= INT_MAX && t.size(2) <= INT_MAX && leading_dim(t) <= INT_MAX;
}

void fast(at::Tensor& c, const at::Tensor& a_in, bool ta, const at::Tensor& b_in, bool tb,
          float beta) {
  const at::Tensor a = blas_readable(a_in), b = blas_readable(b_in);
  const int64_t N = c.size(0);
  const int m = static_cast<int>(c.size(1)), p = static_cast<int>(c.size(2));
  const int k = static_cast<int>(ta ? a.size(1) : a.size(2));
  const int lda = static_cast<int>(leading_dim(a)), ldb = static_cast<int>(leading_dim(b));
  const int ldc = static_cast<int>(leading_dim(c));
  const int64_t sa = a.stride(0), sb = b.stride(0), sc = c.stride(0);
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  float* pc = c.data_ptr<float>();
  // Row-major c = op(a) · op(b) is column-major cᵀ = op(b)ᵀ · op(a)ᵀ: BLAS
  // reads each row-major operand as its transpose, so the flags carry over
  // with the operands swapped.
  const char tra = ta ? 'T' : 'N', trb = tb ? 'T' : 'N';
  const float one = 1.0f;
  at::parallel_for(0, N, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      sgemm_(&trb, &tra, &p, &m, &k, &one, pb + i * sb, &ldb, pa + i * sa, &lda, &beta, pc + i * sc,
             &ldc);
    }
  });
}

}  // namespace

void batched_gemm(at::Tensor& c, const at::Tensor& a, bool transpose_a, const at::Tensor& b,
                  bool transpose_b, double beta, KernelImpl impl) {
  TORCH_CHECK(a.dim() == 3 && b.dim() == 3 && c.dim() == 3, kOp, ": expected 3-d a, b and c, got ",
              a.sizes(), ", ", b.sizes(), ", ", c.sizes());
  const int64_t N = c.size(0), M = c.size(1), P = c.size(2);
  const int64_t am = transpose_a ? a.size(2) : a.size(1), K = transpose_a ? a.size(1) : a.size(2);
  const int64_t bk = transpose_b ? b.size(2) : b.size(1), bp = transpose_b ? b.size(1) : b.size(2);
  TORCH_CHECK(a.size(0) == N && b.size(0) == N && am == M && bk == K && bp == P, kOp,
              ": shapes do not chain: c ", c.sizes(), ", a ", a.sizes(),
              transpose_a ? " (transposed)" : "", ", b ", b.sizes(),
              transpose_b ? " (transposed)" : "");
  TORCH_CHECK(a.scalar_type() == c.scalar_type() && b.scalar_type() == c.scalar_type(), kOp,
              ": expected one dtype, got ", a.scalar_type(), ", ", b.scalar_type(), ", ",
              c.scalar_type());
  TORCH_CHECK(a.device() == c.device() && b.device() == c.device(), kOp,
              ": expected a, b and c on one device");
  RECORD_FUNCTION("dtcl::batched_gemm", std::vector<c10::IValue>({a, b}));
  if (N == 0 || M == 0 || P == 0) return;
  const bool blas = use_fast_kernel(impl, c, kOp) && c.scalar_type() == at::kFloat &&
                    leading_dim(c) > 0 && K > 0 && fits_int(c) && fits_int(a) && fits_int(b);
  if (blas) {
    fast(c, a, transpose_a, b, transpose_b, static_cast<float>(beta));
    return;
  }
  const at::Tensor oa = transpose_a ? a.transpose(1, 2) : a;
  const at::Tensor ob = transpose_b ? b.transpose(1, 2) : b;
  if (beta == 0) {
    at::bmm_out(c, oa, ob);  // ignores c's old values
  } else {
    c.baddbmm_(oa, ob, beta, 1.0);
  }
}

at::Tensor batched_matmul(const at::Tensor& a, bool transpose_a, const at::Tensor& b,
                          bool transpose_b, KernelImpl impl) {
  TORCH_CHECK(a.dim() == 3 && b.dim() == 3, kOp, ": expected 3-d a and b, got ", a.sizes(), ", ",
              b.sizes());
  const int64_t M = transpose_a ? a.size(2) : a.size(1);
  const int64_t P = transpose_b ? b.size(1) : b.size(2);
  at::Tensor c = at::empty({a.size(0), M, P}, a.options());
  batched_gemm(c, a, transpose_a, b, transpose_b, 0.0, impl);
  return c;
}

}  // namespace dtcl::ops
