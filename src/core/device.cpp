#include "core/device.h"

#include <torch/cuda.h>

#include "core/error.h"

namespace dtcl {

c10::Device parse_device(const std::string& text) {
  if (text == "cpu") return c10::Device(c10::kCPU);
  if (text.rfind("cuda", 0) == 0) {
    DTCL_CHECK(torch::cuda::is_available(), ErrorKind::kUsage, "--device", "'", text,
               "' requested but this libtorch has no CUDA device available");
    int index = 0;
    if (text.size() > 4) {
      DTCL_CHECK(text[4] == ':' && text.size() > 5, ErrorKind::kUsage, "--device",
                 "expected cpu, cuda or cuda:N, got '", text, "'");
      try {
        index = std::stoi(text.substr(5));
      } catch (...) {
        DTCL_FAIL(ErrorKind::kUsage, "--device", "expected cpu, cuda or cuda:N, got '", text, "'");
      }
      DTCL_CHECK(index >= 0 && index < static_cast<int>(torch::cuda::device_count()),
                 ErrorKind::kUsage, "--device", "no CUDA device ", index, " (have ",
                 torch::cuda::device_count(), ")");
    }
    return c10::Device(c10::kCUDA, static_cast<c10::DeviceIndex>(index));
  }
  DTCL_FAIL(ErrorKind::kUsage, "--device", "expected cpu, cuda or cuda:N, got '", text, "'");
}

}  // namespace dtcl
