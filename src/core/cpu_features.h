// CPU instruction-set features, read from /proc/cpuinfo (Linux), for the
// modes that need them (bf16 inference and training need AVX-512 BF16), and
// the check the CPU kernels pick their AVX2 copies by.
#pragma once

#include <string>

namespace dtcl {

/// True when the first processor entry of `cpuinfo_text` (the contents of
/// /proc/cpuinfo) lists `flag` as a whole word in its "flags" line.
bool cpuinfo_has_flag(const std::string& cpuinfo_text, const std::string& flag);

/// cpuinfo_has_flag on this machine's /proc/cpuinfo (false if unreadable).
bool cpu_has_flag(const std::string& flag);

/// AVX2 and FMA (the CPU kernels' vector copies), asked of the CPU once.
bool cpu_has_avx2_fma();

/// Throws dtcl::Error(kUsage) naming `where` when this CPU lacks AVX-512
/// BF16 (oneDNN's bfloat16 kernels; without it bf16 would be emulated).
void require_cpu_bf16(const std::string& where);

}  // namespace dtcl
