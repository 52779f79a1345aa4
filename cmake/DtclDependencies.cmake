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
# libtorch's own OpenMP runtime (libgomp): the kernels' at::parallel_for needs
# it at compile time (DtclTargets.cmake, dtcl_openmp).
find_package(OpenMP REQUIRED COMPONENTS CXX)
# zlib: CRC-32 of checkpoint and state-dict zip entries (libtorch depends on it too).
find_package(ZLIB REQUIRED)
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

# oneDNN's C++ API (libdnnl-dev) for the Winograd convolutions of
# src/ops/conv2d_winograd_cpu.cpp: the same libdnnl.so.2 libtorch runs its
# convolutions on.
find_path(DTCL_DNNL_INCLUDE dnnl.hpp)
find_library(DTCL_DNNL_LIBRARY NAMES dnnl)
if(NOT DTCL_DNNL_INCLUDE OR NOT DTCL_DNNL_LIBRARY)
  message(FATAL_ERROR "oneDNN headers or library not found: install libdnnl-dev")
endif()
add_library(dtcl_dnnl INTERFACE)
target_include_directories(dtcl_dnnl SYSTEM INTERFACE ${DTCL_DNNL_INCLUDE})
target_link_libraries(dtcl_dnnl INTERFACE ${DTCL_DNNL_LIBRARY})

if(DTCL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(DTCL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# The allocator. Sanitizer builds keep the system allocator (ASan replaces it).
if(DTCL_SANITIZE_ADDRESS OR DTCL_BUILD_FUZZERS)
  set(DTCL_ALLOCATOR system)
endif()
if(DTCL_ALLOCATOR STREQUAL "tcmalloc")
  pkg_check_modules(TCMALLOC REQUIRED IMPORTED_TARGET libtcmalloc_minimal)
  add_library(dtcl_allocator INTERFACE)
  # --no-as-needed: no symbol names tcmalloc, it replaces malloc itself, so an
  # --as-needed linker would drop it.
  target_link_options(dtcl_allocator INTERFACE "LINKER:--push-state,--no-as-needed"
                      "LINKER:-L${TCMALLOC_LIBRARY_DIRS}" "LINKER:-ltcmalloc_minimal"
                      "LINKER:--pop-state")
  target_compile_definitions(dtcl_allocator INTERFACE DTCL_LINKED_ALLOCATOR="tcmalloc_minimal")
  message(STATUS "dtcl: allocator tcmalloc_minimal ${TCMALLOC_VERSION}")
elseif(DTCL_ALLOCATOR STREQUAL "system")
  add_library(dtcl_allocator INTERFACE)
  target_compile_definitions(dtcl_allocator INTERFACE DTCL_LINKED_ALLOCATOR="glibc malloc")
  message(STATUS "dtcl: allocator system malloc")
else()
  message(FATAL_ERROR "DTCL_ALLOCATOR must be tcmalloc or system, got '${DTCL_ALLOCATOR}'")
endif()
