# strata_eval: the metrics behind `strata eval` (trajectory: ATE; map: detection rate,
# false-obstacle rate, IoU, and the map_server reader; voxels: precision and recall of OctoMap
# trees). A plain library: the CLI and the eval plugin (eval.detection, hence
# position-independent) link it, the tests use it directly.
# The TUM reader, the relations files and the relations metric are strata::formats' (formats/),
# shared with the drivers, the io plugin and the SLAM tests.
find_package(octomap REQUIRED)  # voxel_eval: .bt trees
add_library(strata_eval STATIC trajectory_eval.cpp map_eval.cpp voxel_eval.cpp)
set_target_properties(strata_eval PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(strata_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_eval PUBLIC strata::sdk strata::formats ${OCTOMAP_LIBRARIES}
                                  PRIVATE yaml-cpp)
# Public: voxel_eval.h only declares octomap::OcTree, but its users (the CLI, the tests) build trees.
target_include_directories(strata_eval SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})

if(STRATA_BUILD_TESTS)
  add_executable(eval_tests tests/trajectory_eval_test.cpp tests/eval_cli_test.cpp
                            tests/map_eval_test.cpp tests/voxel_eval_test.cpp)
  # The map tests write map_server files with io.map_writer's renderers and read them back.
  target_link_libraries(eval_tests PRIVATE strata_eval GTest::gtest_main)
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
  add_dependencies(eval_tests strata)
  if(STRATA_BUILD_PLUGINS)
    add_dependencies(eval_tests strata_drivers strata_io)
  endif()
  gtest_discover_tests(eval_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
