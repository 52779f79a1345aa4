# Helpers that give every project target the same flags, so the precompiled
# torch header can be shared between them (REUSE_FROM needs equal flags).

function(dtcl_target_flags target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  if(DTCL_WARNINGS_ALL)
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  endif()
  if(DTCL_FATAL_WARNINGS)
    # GCC 12's -Wmaybe-uninitialized and -Wdangling-pointer report false
    # positives inside inlined libtorch / yaml-cpp / std::function code; they
    # stay visible as warnings but do not fail the build.
    target_compile_options(${target} PRIVATE -Werror -Wno-error=maybe-uninitialized
                           -Wno-error=dangling-pointer)
  endif()
  if(DTCL_SANITIZE_ADDRESS)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# dtcl_openmp(target): compile with OpenMP and link its runtime. at::parallel_for
# is a header template: it splits its range over ATen's OpenMP threads only in
# a translation unit compiled with OpenMP, and without it runs the whole range
# on the calling thread (every kernel in src/ops did, until this was set). The
# runtime is libtorch's (libgomp), so the kernels share ATen's thread pool.
function(dtcl_openmp target)
  target_compile_options(${target} PRIVATE
    $<TARGET_PROPERTY:OpenMP::OpenMP_CXX,INTERFACE_COMPILE_OPTIONS>)
  target_link_libraries(${target} PUBLIC $<LINK_ONLY:OpenMP::OpenMP_CXX>)
endfunction()

# dtcl_use_pch(target aten|torch|none): reuse one of the two shared PCHs.
# `aten` (<ATen/ATen.h>, ~3 s per TU) suits kernels and tensor maths; `torch`
# (<torch/torch.h>, ~10 s per TU) suits nn modules. A PCH is force-included
# in every TU of the target, so targets that are mostly torch-free use none
# and include the narrow headers they need. The `aten` targets are the
# kernels and their tests: they compile with OpenMP (dtcl_openmp), PCH or not.
function(dtcl_use_pch target kind)
  if(kind STREQUAL "aten")
    dtcl_openmp(${target})
  endif()
  if(DTCL_USE_PCH AND NOT kind STREQUAL "none")
    target_precompile_headers(${target} REUSE_FROM dtcl_${kind}_pch)
  endif()
endfunction()

# dtcl_add_layer(NAME DIR <dir> PCH aten|torch|none DEPS <targets...>)
# One static library per source folder; sources are globbed so that adding a
# file never needs a CMake edit. Dependencies must only point down the layers.
function(dtcl_add_layer name)
  cmake_parse_arguments(ARG "" "DIR;PCH" "DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS
       ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_DIR}/*.cpp)
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  dtcl_target_flags(${name})
  dtcl_use_pch(${name} ${ARG_PCH})
endfunction()

# dtcl_add_test(NAME DIR <dir> PCH aten|torch|none DEPS <targets...>)
# One gtest executable per test folder, with the project's own gtest main.
function(dtcl_add_test name)
  cmake_parse_arguments(ARG "" "DIR;PCH" "DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS
       ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_DIR}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} dtcl_test_main GTest::gtest)
  target_compile_definitions(${name} PRIVATE
    DTCL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DTCL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  dtcl_target_flags(${name})
  dtcl_use_pch(${name} ${ARG_PCH})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120
    PROPERTIES ENVIRONMENT "DTCL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()
