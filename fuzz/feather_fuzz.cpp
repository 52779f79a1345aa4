// libFuzzer target for the Feather v2 reader: any input must either decode
// or raise dtcl::Error — never crash, read out of bounds (ASan) or make a
// huge allocation (libFuzzer's -malloc_limit_mb).
//
//   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DDTCL_BUILD_FUZZERS=ON
//   ninja -C build-fuzz dtcl_fuzz_feather
//   build-fuzz/fuzz/dtcl_fuzz_feather -max_total_time=60 -malloc_limit_mb=512 corpus/
#include <cstddef>
#include <cstdint>

#include "core/error.h"
#include "data/av2/feather_table.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    dtcl::data::feather::FeatherTable t = dtcl::data::feather::parse_feather(data, size, "fuzz");
    // Touch every decoded value through the public API as well.
    for (const auto& c : t.columns()) {
      for (int64_t r = 0; r < t.num_rows() && r < 64; ++r) (void)t.format_value(c, r);
    }
  } catch (const dtcl::Error&) {
  }
  return 0;
}
