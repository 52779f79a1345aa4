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
dtcl_add_test(dtcl_ops_tests    DIR ops PCH aten    DEPS dtcl_ops)
dtcl_add_test(dtcl_eval_tests   DIR eval PCH none   DEPS dtcl_eval)
dtcl_add_test(dtcl_data_tests   DIR data PCH none   DEPS dtcl_data)
dtcl_add_test(dtcl_models_tests DIR models PCH torch DEPS dtcl_models)
dtcl_add_test(dtcl_losses_tests DIR losses PCH torch DEPS dtcl_losses)
dtcl_add_test(dtcl_train_tests  DIR train PCH torch  DEPS dtcl_train)
dtcl_add_test(dtcl_vis_tests    DIR vis PCH none    DEPS dtcl_vis)
dtcl_add_test(dtcl_cli_tests    DIR cli PCH none    DEPS dtcl_cli)
