# Every third-party dependency is found here, once, as an imported target.
find_package(Torch REQUIRED)
# A CUDA libtorch (configure with -DTorch_DIR=<libtorch>/share/cmake/Torch
# -DDTCL_WITH_CUDA=ON) provides the torch_cuda target; the code then enables
# the CUDA device paths (ProcessGroupNCCL, autocast). CPU kernels stay CPU-only
# and every other path runs on the configured device.
if(DTCL_WITH_CUDA)
  if(NOT TARGET torch_cuda)
    message(FATAL_ERROR "DTCL_WITH_CUDA=ON but ${Torch_DIR} is a CPU-only libtorch")
  endif()
  add_compile_definitions(DTCL_WITH_CUDA=1)
endif()
find_package(Threads REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GEOS REQUIRED IMPORTED_TARGET geos)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(simdjson REQUIRED)

if(TARGET yaml-cpp::yaml-cpp)
  set(DTCL_YAML_TARGET yaml-cpp::yaml-cpp)
else()
  set(DTCL_YAML_TARGET yaml-cpp)
endif()

# c10d's Gloo backend: the headers ship with libtorch-dev, the library with
# libtorch; gloo headers come from libgloo-dev.
find_path(DTCL_GLOO_INCLUDE gloo/config.h)
if(NOT DTCL_GLOO_INCLUDE)
  message(FATAL_ERROR "gloo headers not found: install libgloo-dev")
endif()

if(DTCL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(DTCL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
