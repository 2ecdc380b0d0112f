# strata-eval: `strata eval traj|map|voxels` (eval_command.h); the metrics are metrics/'s.
add_executable(strata_eval_tool eval_main.cpp eval_command.cpp)
set_target_properties(strata_eval_tool PROPERTIES OUTPUT_NAME strata-eval)
target_include_directories(strata_eval_tool PRIVATE ${PROJECT_SOURCE_DIR}/tools/common)
target_link_libraries(strata_eval_tool PRIVATE strata_metrics strata::formats CLI11::CLI11)

if(STRATA_BUILD_TESTS)
  add_executable(eval_tests tests/eval_cli_test.cpp)
  target_link_libraries(eval_tests PRIVATE strata_metrics GTest::gtest_main)
  target_include_directories(eval_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  if(STRATA_BUILD_PLUGINS)
    target_link_libraries(eval_tests PRIVATE strata_io_core)
  endif()
  set(data_dir ${PROJECT_SOURCE_DIR}/../shared/data)
  target_compile_definitions(eval_tests PRIVATE
    STRATA_BINARY="$<TARGET_FILE:strata>"
    STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STRATA_MIT_CSAIL_RELATIONS="${data_dir}/mit-csail/mit-csail.relations"
    STRATA_MIT_CSAIL_CLF="${data_dir}/mit-csail/mit-csail.clf"
    STRATA_HAVE_PLUGINS=$<BOOL:${STRATA_BUILD_PLUGINS}>)
  # The CLI test runs `strata run` (drivers, io plugins) and `strata eval`.
  add_dependencies(eval_tests strata strata_eval_tool)
  if(STRATA_BUILD_PLUGINS)
    add_dependencies(eval_tests strata_drivers strata_io)
  endif()
  gtest_discover_tests(eval_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
