# The "eval" plugin: stages that score results against ground truth (eval.detection,
# eval.trajectory). The metrics are metrics/' strata_metrics (map figures, ATE), shared with
# `strata eval`; the map_server, TUM and relations readers, the relations metric and the atomic
# writer are strata::formats'.
add_library(strata_eval_stages STATIC detection_stage.cpp trajectory_stage.cpp)
set_target_properties(strata_eval_stages PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_eval_stages PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_eval_stages PUBLIC strata::sdk strata_metrics strata::formats)
# Each stage's spec() sits beside its class and reads its schema from
# "strata_eval_plugin_schemas.h".
strata_embed_schemas(strata_eval_stages NAME strata_eval_plugin
                     SCHEMAS schemas/eval.detection.json schemas/eval.trajectory.json)

strata_add_plugin(strata_eval_plugin
  SOURCES plugin.cpp
  SCHEMAS schemas/eval.detection.json schemas/eval.trajectory.json
  LIBRARIES strata_eval_stages)
# strata_eval names the metrics library already; the plugin's file is strata_eval.so all the same,
# like its siblings strata_io.so and strata_mapping.so.
set_target_properties(strata_eval_plugin PROPERTIES OUTPUT_NAME strata_eval)

if(STRATA_BUILD_TESTS)
  # The stage tests run eval.detection and eval.trajectory under strata::testing::StageRunner
  # (their real schemas).
  add_executable(eval_plugin_tests tests/detection_stage_test.cpp tests/trajectory_stage_test.cpp)
  target_link_libraries(eval_plugin_tests PRIVATE strata_eval_stages strata::testing
                                                  GTest::gtest_main)
  gtest_discover_tests(eval_plugin_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

  # Table 1 end to end: `strata sim` the paper room, `strata run pipelines/paper_2p5d.yaml`, the
  # eval JSON read back (about a minute: render, SLAM, stereo).
  add_executable(paper_room_table1_test tests/paper_room_table1_test.cpp)
  target_include_directories(paper_room_table1_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  find_package(octomap REQUIRED)
  target_include_directories(paper_room_table1_test SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(paper_room_table1_test PRIVATE nlohmann_json::nlohmann_json
                                                       GTest::gtest_main ${OCTOMAP_LIBRARIES})
  target_compile_definitions(paper_room_table1_test PRIVATE
    STRATA_BINARY="$<TARGET_FILE:strata>"
    STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STRATA_HAVE_PLUGINS=$<BOOL:${STRATA_BUILD_PLUGINS}>)
  add_dependencies(paper_room_table1_test strata strata_eval_plugin)
  if(STRATA_BUILD_PLUGINS)
    add_dependencies(paper_room_table1_test strata_drivers strata_io strata_mapping strata_slam
                                            strata_stereo strata_calib)
  endif()
  gtest_discover_tests(paper_room_table1_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()
