#include "core/cpu_features.h"

#include <fstream>
#include <sstream>

#include "core/error.h"

namespace dtcl {

bool cpuinfo_has_flag(const std::string& cpuinfo_text, const std::string& flag) {
  std::istringstream in(cpuinfo_text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) != 0) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream words(line.substr(colon + 1));
    std::string w;
    while (words >> w) {
      if (w == flag) return true;
    }
    return false;  // only the first processor's line
  }
  return false;
}

bool cpu_has_flag(const std::string& flag) {
  std::ifstream f("/proc/cpuinfo");
  if (!f) return false;
  std::ostringstream text;
  text << f.rdbuf();
  return cpuinfo_has_flag(text.str(), flag);
}

bool cpu_has_avx2_fma() {
#if defined(__x86_64__)
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
#else
  return false;
#endif
}

void require_cpu_bf16(const std::string& where) {
  DTCL_CHECK(cpu_has_flag("avx512_bf16"), ErrorKind::kUsage, where,
             "bf16 needs a CPU with AVX-512 BF16 (avx512_bf16 in /proc/cpuinfo); "
             "this one has none, use fp32");
}

}  // namespace dtcl
