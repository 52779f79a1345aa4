#include "ops/kernel_impl.h"

#include <ATen/Parallel.h>
#include <c10/util/Exception.h>

#include <algorithm>
#include <mutex>
#include <set>
#include <thread>

namespace dtcl::ops {

const char* to_string(KernelImpl impl) {
  switch (impl) {
    case KernelImpl::kAuto: return "auto";
    case KernelImpl::kFast: return "fast";
    case KernelImpl::kReference: return "reference";
  }
  return "unknown";
}

std::ostream& operator<<(std::ostream& os, KernelImpl impl) { return os << to_string(impl); }

bool use_fast_kernel(KernelImpl impl, const at::Tensor& t, const char* op) {
  const bool on_cpu = t.device().is_cpu();
  switch (impl) {
    case KernelImpl::kAuto: return on_cpu;
    case KernelImpl::kFast:
      TORCH_CHECK(on_cpu, op, ": the fast kernel runs on CPU tensors only, got a tensor on ",
                  t.device());
      return true;
    case KernelImpl::kReference: return false;
  }
  return false;
}

int kernel_threads() {
  std::mutex mu;
  std::set<std::thread::id> ids;
  const int64_t n = 64 * std::max(1, at::get_num_threads());
  at::parallel_for(0, n, 1, [&](int64_t, int64_t) {
    const std::lock_guard<std::mutex> lock(mu);
    ids.insert(std::this_thread::get_id());
  });
  return static_cast<int>(ids.size());
}

}  // namespace dtcl::ops
