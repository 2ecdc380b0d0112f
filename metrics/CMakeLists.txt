# strata_metrics: every evaluation metric in one place, used by the eval stages (plugins/eval:
# eval.detection), `strata eval` (tools/eval) and the tests: trajectories (ATE; the relations
# metric is strata::formats'), maps (detection rate, false-obstacle rate, IoU; the map_server
# files are strata::formats'), voxels (precision and recall of OctoMap trees).
# Position-independent: a plugin links it.
find_package(octomap REQUIRED)  # voxel_eval: .bt trees
add_library(strata_metrics STATIC trajectory_eval.cpp map_eval.cpp voxel_eval.cpp)
# The name the eval plugin and older CMake files link.
add_library(strata_eval ALIAS strata_metrics)
set_target_properties(strata_metrics PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(strata_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_metrics PUBLIC strata::sdk strata::formats ${OCTOMAP_LIBRARIES})
# Public: voxel_eval.h only declares octomap::OcTree, but its users (the CLI, the tests) build trees.
target_include_directories(strata_metrics SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})

if(STRATA_BUILD_TESTS)
  add_executable(metrics_tests tests/trajectory_eval_test.cpp tests/map_eval_test.cpp
                               tests/voxel_eval_test.cpp)
  # The map tests score maps read back from map_server files (strata::formats).
  target_link_libraries(metrics_tests PRIVATE strata_metrics GTest::gtest_main)
  target_include_directories(metrics_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(metrics_tests PRIVATE STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(metrics_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# libFuzzer harness (cmake/StrataFuzz.cmake; inputs in fuzz/octomap_bt/).
strata_add_fuzzer(octomap_bt SOURCES fuzz/octomap_bt_fuzz.cpp LIBRARIES strata_metrics
                  MAX_LEN 131072)
