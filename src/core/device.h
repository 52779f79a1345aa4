// The device every tensor is created on. Parsed once from "--device" or the
// config ("cpu", "cuda", "cuda:N"); a CUDA device on a CPU-only libtorch is a
// usage error, never a crash.
#pragma once

#include <c10/core/Device.h>
#include <string>

namespace dtcl {

/// Parses "cpu" / "cuda" / "cuda:N"; throws dtcl::Error(kUsage, "--device").
c10::Device parse_device(const std::string& text);

}  // namespace dtcl
