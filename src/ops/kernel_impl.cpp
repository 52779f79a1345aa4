#include "ops/kernel_impl.h"

#include <c10/util/Exception.h>

namespace dtcl::ops {

const char* to_string(KernelImpl impl) {
  switch (impl) {
    case KernelImpl::kAuto:
      return "auto";
    case KernelImpl::kFast:
      return "fast";
    case KernelImpl::kReference:
      return "reference";
  }
  return "unknown";
}

std::ostream& operator<<(std::ostream& os, KernelImpl impl) {
  return os << to_string(impl);
}

bool use_fast_kernel(KernelImpl impl, const at::Tensor& t, const char* op) {
  const bool on_cpu = t.device().is_cpu();
  switch (impl) {
    case KernelImpl::kAuto:
      return on_cpu;
    case KernelImpl::kFast:
      TORCH_CHECK(on_cpu, op, ": the fast kernel runs on CPU tensors only, got a tensor on ",
                  t.device());
      return true;
    case KernelImpl::kReference:
      return false;
  }
  return false;
}

}  // namespace dtcl::ops
