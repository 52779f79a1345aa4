# libFuzzer targets (clang only): -DDTCL_BUILD_FUZZERS=ON with CC=clang CXX=clang++;
# scripts/fuzz.sh configures, builds and runs them. Each target compiles the
# parser's own sources (not the project libraries) with sanitizer coverage,
# AddressSanitizer and UBSan; UBSan findings abort like ASan's, so libFuzzer
# records them as crashes. Only the state-dict target links libtorch.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DTCL_BUILD_FUZZERS needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()

set(dtcl_fuzz_sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
set(src ${PROJECT_SOURCE_DIR}/src)

# dtcl_add_fuzzer(NAME SOURCES <files...> LIBS <targets...>)
function(dtcl_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_input.cpp
                 ${src}/core/error.cpp)
  target_include_directories(${name} PRIVATE ${src} ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_features(${name} PRIVATE cxx_std_17)
  target_compile_options(${name} PRIVATE ${dtcl_fuzz_sanitizers} -fno-omit-frame-pointer -g)
  target_link_options(${name} PRIVATE ${dtcl_fuzz_sanitizers})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
endfunction()

dtcl_add_fuzzer(dtcl_fuzz_feather
  SOURCES feather_fuzz.cpp ${src}/data/av2/feather_reader.cpp ${src}/data/av2/feather_table.cpp
          ${src}/data/av2/flatbuf.cpp
  LIBS PkgConfig::LZ4 PkgConfig::ZSTD)

dtcl_add_fuzzer(dtcl_fuzz_config
  SOURCES config_fuzz.cpp ${src}/core/config/tree.cpp ${src}/core/config/schema.cpp
          ${src}/core/hash.cpp ${src}/core/io/atomic_file.cpp ${src}/train/experiment_config.cpp
          ${src}/train/method_rules.cpp
  LIBS ${DTCL_YAML_TARGET} Eigen3::Eigen)

dtcl_add_fuzzer(dtcl_fuzz_nuscenes
  SOURCES nuscenes_fuzz.cpp ${src}/data/nuscenes/nuscenes_db.cpp
          ${src}/data/nuscenes/string_arena.cpp ${src}/data/nuscenes/token_index.cpp
          ${src}/core/geometry/pose.cpp
  LIBS simdjson::simdjson Eigen3::Eigen Threads::Threads)

dtcl_add_fuzzer(dtcl_fuzz_nusc_map
  SOURCES nusc_map_fuzz.cpp ${src}/data/map/nusc_map.cpp ${src}/data/map/geos_context.cpp
          ${src}/core/geometry/polyline.cpp ${src}/core/geometry/pose.cpp
  LIBS simdjson::simdjson PkgConfig::GEOS Eigen3::Eigen)

dtcl_add_fuzzer(dtcl_fuzz_calib
  SOURCES calib_fuzz.cpp ${src}/data/calib/calib_json.cpp ${src}/core/io/atomic_file.cpp
          ${src}/core/geometry/pose.cpp ${src}/core/geometry/polyline.cpp
  LIBS nlohmann_json::nlohmann_json Eigen3::Eigen)

dtcl_add_fuzzer(dtcl_fuzz_map_json
  SOURCES map_json_fuzz.cpp ${src}/eval/map_json.cpp ${src}/core/huge_pages.cpp
          ${src}/core/io/atomic_file.cpp ${src}/eval/chamfer_ap.cpp ${src}/eval/chamfer.cpp
          ${src}/eval/resample.cpp ${src}/eval/buffer_gate.cpp ${src}/core/geometry/polyline.cpp
  LIBS simdjson::simdjson nlohmann_json::nlohmann_json PkgConfig::GEOS Threads::Threads)

# The zip entry check (CRC-32s) runs before libtorch's reader on the same bytes.
set(zip_check_srcs)
foreach(f core/io/zip_check.cpp core/io/crc32.cpp)
  if(EXISTS ${src}/${f})
    list(APPEND zip_check_srcs ${src}/${f})
  endif()
endforeach()
dtcl_add_fuzzer(dtcl_fuzz_state_dict
  SOURCES state_dict_fuzz.cpp ${src}/models/state_dict_io.cpp ${zip_check_srcs}
  LIBS torch $<TARGET_NAME_IF_EXISTS:ZLIB::ZLIB>)

# The name tables of weight conversion (weights/maptr_weight_map.cpp): plain
# C++ (c10 for its assertions), the same rules `dtcl convert-weights` applies to a checkpoint's keys.
dtcl_add_fuzzer(dtcl_fuzz_weight_map
  SOURCES weight_map_fuzz.cpp ${src}/weights/maptr_weight_map.cpp
  LIBS torch)
