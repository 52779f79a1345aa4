include(GoogleTest)

# The project's gtest main: seeds, sets threads and skips *_CUDA tests on
# machines without CUDA.
add_library(dtcl_test_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/test_paths.cpp)
target_include_directories(dtcl_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dtcl_test_main PUBLIC dtcl_core GTest::gtest)
target_compile_definitions(dtcl_test_main PRIVATE DTCL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dtcl_target_flags(dtcl_test_main)

dtcl_add_test(dtcl_core_tests   DIR core PCH none   DEPS dtcl_core)
# The kernel benchmarks' own test lives beside the kernels' tests.
dtcl_add_test(dtcl_ops_tests    DIR ops PCH aten    DEPS dtcl_ops dtcl_kernel_bench)
dtcl_add_test(dtcl_writers_tests DIR writers PCH none DEPS dtcl_writers)
dtcl_add_test(dtcl_eval_tests   DIR eval PCH none   DEPS dtcl_eval)
# The reader tests make their Feather / AV2 fixtures with the synthetic
# world's writers.
dtcl_add_test(dtcl_data_tests   DIR data PCH none   DEPS dtcl_data dtcl_synth)
dtcl_add_test(dtcl_synth_tests  DIR synth PCH none  DEPS dtcl_synth)
dtcl_add_test(dtcl_models_tests DIR models PCH torch DEPS dtcl_models)
dtcl_add_test(dtcl_weights_tests DIR weights PCH torch DEPS dtcl_train dtcl_weights)
dtcl_add_test(dtcl_predict_tests DIR predict PCH torch DEPS dtcl_predict dtcl_train dtcl_synth)
dtcl_add_test(dtcl_losses_tests DIR losses PCH torch DEPS dtcl_losses)
dtcl_add_test(dtcl_train_tests  DIR train PCH torch  DEPS dtcl_train dtcl_synth)
dtcl_add_test(dtcl_vis_tests    DIR vis PCH none    DEPS dtcl_vis)
dtcl_add_test(dtcl_cli_tests    DIR cli PCH none    DEPS dtcl_cli)

# The include graph of src/ against the layer table (tools/check_layers.py):
# no include points to a higher or sibling layer, no cycle inside a layer.
find_program(DTCL_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DTCL_PYTHON3)
  find_program(DTCL_PYTHON3 NAMES python3)
endif()
if(DTCL_PYTHON3)
  add_test(NAME layers COMMAND ${DTCL_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/check_layers.py
                               --src ${PROJECT_SOURCE_DIR}/src)
  add_test(NAME layers_self_test COMMAND ${DTCL_PYTHON3}
                                         ${PROJECT_SOURCE_DIR}/tools/check_layers.py --self-test)
  # StreamMapNet's Argoverse 2 log lists → a splits file (data/splits/README.md).
  add_test(NAME av2_split_lists COMMAND ${DTCL_PYTHON3}
                                        ${PROJECT_SOURCE_DIR}/tools/av2_split_lists.py --self-test)
endif()
