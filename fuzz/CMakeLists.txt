# libFuzzer targets (clang only): -DDTCL_BUILD_FUZZERS=ON -DCMAKE_CXX_COMPILER=clang++.
# Built with AddressSanitizer + UBSan so out-of-bounds reads are caught.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DTCL_BUILD_FUZZERS needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()

# The reader's own sources are compiled into the fuzzer with sanitizer
# coverage instead of linking dtcl_data, whose other files need torch.
add_executable(dtcl_fuzz_feather
  ${CMAKE_CURRENT_SOURCE_DIR}/feather_fuzz.cpp
  ${PROJECT_SOURCE_DIR}/src/data/av2/feather_reader.cpp
  ${PROJECT_SOURCE_DIR}/src/data/av2/feather_table.cpp
  ${PROJECT_SOURCE_DIR}/src/data/av2/flatbuf.cpp
  ${PROJECT_SOURCE_DIR}/src/core/error.cpp)
target_include_directories(dtcl_fuzz_feather PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_features(dtcl_fuzz_feather PRIVATE cxx_std_17)
target_compile_options(dtcl_fuzz_feather PRIVATE
  -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer -g)
target_link_options(dtcl_fuzz_feather PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(dtcl_fuzz_feather PRIVATE PkgConfig::LZ4 PkgConfig::ZSTD)
