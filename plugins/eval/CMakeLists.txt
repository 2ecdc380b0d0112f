# The "eval" plugin: stages that score results against ground truth (eval.detection). The metric
# and the map_server reader are tools/eval's strata_eval, shared with `strata eval map`; the
# atomic writer is plugins/io's, compiled in from source as tools/eval does with its TUM reader.
add_library(strata_eval_stages STATIC detection_stage.cpp
                                      ${PROJECT_SOURCE_DIR}/plugins/io/atomic_file.cpp)
set_target_properties(strata_eval_stages PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_eval_stages PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                     ${PROJECT_SOURCE_DIR}/plugins/io)
target_link_libraries(strata_eval_stages PUBLIC strata::sdk strata_eval)

strata_add_plugin(strata_eval_plugin
  SOURCES plugin.cpp
  SCHEMAS schemas/eval.detection.json
  LIBRARIES strata_eval_stages)
# strata_eval names the metrics library already; the plugin's file is strata_eval.so all the same,
# like its siblings strata_io.so and strata_mapping.so.
set_target_properties(strata_eval_plugin PROPERTIES OUTPUT_NAME strata_eval)

if(STRATA_BUILD_TESTS)
  add_executable(eval_plugin_tests tests/detection_stage_test.cpp)
  # The fake StageContext is shared with the drivers tests.
  target_include_directories(eval_plugin_tests PRIVATE ${PROJECT_SOURCE_DIR}/plugins/drivers/tests)
  target_link_libraries(eval_plugin_tests PRIVATE strata_eval_stages GTest::gtest_main)
  gtest_discover_tests(eval_plugin_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
