# Each custom kernel timed against its reference (dtcl bench --kernels, the
# kernel benchmarks and their test); compiled like the kernels, with OpenMP.
add_library(dtcl_kernel_bench STATIC ${CMAKE_CURRENT_SOURCE_DIR}/kernel_bench.cpp)
target_include_directories(dtcl_kernel_bench PUBLIC ${PROJECT_SOURCE_DIR}/bench)
target_link_libraries(dtcl_kernel_bench PUBLIC dtcl_ops)
dtcl_target_flags(dtcl_kernel_bench)
dtcl_use_pch(dtcl_kernel_bench aten)
