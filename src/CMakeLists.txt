# The two shared precompiled headers (see dtcl_use_pch). Measured on the
# 2-core machine for a small TU at -O3: <torch/torch.h> 16.6 s without PCH,
# 10 s with; <ATen/ATen.h> 6.9 s without, 2.9 s with.
add_library(dtcl_torch_pch STATIC ${CMAKE_CURRENT_SOURCE_DIR}/pch_anchor.cpp)
add_library(dtcl_aten_pch STATIC ${CMAKE_CURRENT_SOURCE_DIR}/pch_anchor.cpp)
foreach(t dtcl_torch_pch dtcl_aten_pch)
  target_link_libraries(${t} PUBLIC torch)
  dtcl_target_flags(${t})
endforeach()
dtcl_openmp(dtcl_aten_pch)
if(DTCL_USE_PCH)
  target_precompile_headers(dtcl_torch_pch PUBLIC <torch/torch.h> <vector> <string> <memory>)
  target_precompile_headers(dtcl_aten_pch PUBLIC <ATen/ATen.h> <torch/types.h> <vector> <string>)
endif()

# Layers, bottom to top. A layer may only depend on the layers above it here.
dtcl_add_layer(dtcl_core DIR core PCH none
  DEPS torch Threads::Threads Eigen3::Eigen ${DTCL_YAML_TARGET} nlohmann_json::nlohmann_json
       ZLIB::ZLIB dtcl_allocator)
# blas: ops/batched_gemm.cpp calls sgemm_ of the libblas.so.3 libtorch loads
# (OpenBLAS with libopenblas0-openmp installed); dtcl_dnnl: oneDNN for
# ops/conv2d_winograd_cpu.cpp.
dtcl_add_layer(dtcl_ops DIR ops PCH aten
  DEPS dtcl_core blas dtcl_dnnl)
# The AdamW kernel must round as libtorch's optimiser does: no FMA the source
# does not write (src/ops/adamw_update_cpu.cpp); without errno from sqrt the
# loop vectorises. The flags differ from the precompiled header's, so that
# file compiles without it.
set_source_files_properties(ops/adamw_update_cpu.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno" SKIP_PRECOMPILE_HEADERS ON)
# The attention's fused backward passes round as the ATen ops they replace
# (src/ops/attention_tile_cpu.cpp): no FMA the source does not write.
set_source_files_properties(ops/attention_tile_cpu.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off" SKIP_PRECOMPILE_HEADERS ON)
# Writers of logs and outputs (TensorBoard event files, .npy, PNG curves).
dtcl_add_layer(dtcl_writers DIR writers PCH none
  DEPS dtcl_core opencv_core opencv_imgproc opencv_imgcodecs)
dtcl_add_layer(dtcl_eval DIR eval PCH none
  DEPS dtcl_core PkgConfig::GEOS simdjson::simdjson opencv_core opencv_imgproc)
dtcl_add_layer(dtcl_data DIR data PCH none
  DEPS dtcl_core PkgConfig::GEOS PkgConfig::LZ4 PkgConfig::ZSTD simdjson::simdjson
       opencv_core opencv_imgproc opencv_imgcodecs)
# The synthetic world: writes the nuScenes and Argoverse 2 layouts that the
# readers in data read.
dtcl_add_layer(dtcl_synth DIR synth PCH none
  DEPS dtcl_data dtcl_core PkgConfig::LZ4 opencv_core opencv_imgproc opencv_imgcodecs)
# models uses data's batch types (data/batch.h) and ModelDataSpec; data never
# includes models.
dtcl_add_layer(dtcl_models DIR models PCH torch
  DEPS dtcl_data dtcl_ops dtcl_core)
# Importing MapTR / MapTRv2 checkpoints into the model's names.
dtcl_add_layer(dtcl_weights DIR weights PCH torch
  DEPS dtcl_models dtcl_core)
# Prediction: samples -> model -> scored instances, results files.
dtcl_add_layer(dtcl_predict DIR predict PCH torch
  DEPS dtcl_models dtcl_data dtcl_eval dtcl_writers dtcl_core)
dtcl_add_layer(dtcl_losses DIR losses PCH torch
  DEPS dtcl_models dtcl_ops dtcl_data dtcl_core)
dtcl_add_layer(dtcl_train DIR train PCH torch
  DEPS dtcl_losses dtcl_predict dtcl_weights dtcl_writers dtcl_models dtcl_data dtcl_eval
       dtcl_core)
target_include_directories(dtcl_train SYSTEM PUBLIC ${DTCL_GLOO_INCLUDE})

dtcl_add_layer(dtcl_vis DIR vis PCH none
  DEPS dtcl_data dtcl_eval dtcl_core opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)

# The CLI: argument parsing and wiring only.
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(FILTER cli_srcs EXCLUDE REGEX ".*/main\\.cpp$")
add_library(dtcl_cli STATIC ${cli_srcs})
target_link_libraries(dtcl_cli PUBLIC dtcl_train dtcl_vis dtcl_synth dtcl_kernel_bench)
dtcl_target_flags(dtcl_cli)
add_executable(dtcl ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
target_link_libraries(dtcl PRIVATE dtcl_cli)
dtcl_target_flags(dtcl)
