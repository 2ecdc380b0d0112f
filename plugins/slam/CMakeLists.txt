# The "slam" plugin: laser scan matchers that turn scans and odometry into a pose per scan
# (slam.icp, slam.correlative).
#
# The matchers, the local map and the stage logic are a plain static library, so the unit tests
# and the benchmark use them without the plugin loader; the plugin adds only its descriptor and
# the embedded schemas.
add_library(strata_slam_core STATIC scan_points.cpp likelihood_field_2d.cpp point_grid_2d.cpp
  local_map_2d.cpp correlative_matcher.cpp icp_matcher.cpp scan_matching_stage.cpp
  odometry_smoother.cpp
  branch_and_bound_matcher.cpp pose_graph_2d.cpp pose_graph_stage.cpp)
set_target_properties(strata_slam_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_slam_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Ceres (Debian libceres-dev, with SuiteSparse) solves the loop-closure pose graph; only
# pose_graph_2d.cpp includes its headers.
find_package(Ceres REQUIRED)
target_link_libraries(strata_slam_core PUBLIC strata::sdk PRIVATE Ceres::ceres strata::formats)

# Each stage's spec() sits beside its class in the core library, which embeds the schemas; the
# plugin checks and installs the same files.
set(slam_schemas schemas/slam.icp.json schemas/slam.correlative.json schemas/slam.pose_graph.json)
strata_embed_schemas(strata_slam_core NAME strata_slam SCHEMAS ${slam_schemas})

strata_add_plugin(strata_slam
  SOURCES plugin.cpp
  SCHEMAS ${slam_schemas}
  LIBRARIES strata_slam_core)

if(STRATA_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
  add_executable(slam_tests tests/scan_points_test.cpp tests/likelihood_field_2d_test.cpp
    tests/matcher_test.cpp tests/scan_matching_stage_test.cpp tests/real_log_test.cpp
    tests/odometry_smoother_test.cpp
    tests/pose_graph_test.cpp tests/pose_graph_stage_test.cpp tests/battery_test.cpp)
  # The stages run under strata::testing::StageRunner (strata/testing.h); the real logs are read
  # through the drivers' readers and scored with strata::formats' relations metric (that of
  # `strata eval`).
  target_include_directories(slam_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  # The battery (tests/battery_test.cpp) perturbs the logs with perturb.laser_odom, as the
  # battery sweep does.
  target_link_libraries(slam_tests PRIVATE strata_slam_core strata_drivers_core strata_perturb_core
                        strata::formats strata::testing GTest::gtest_main)
  set(data_dir ${PROJECT_SOURCE_DIR}/../shared/data)
  target_compile_definitions(slam_tests PRIVATE
    STRATA_MIT_CSAIL_CLF="${data_dir}/mit-csail/mit-csail.clf"
    STRATA_MIT_CSAIL_RELATIONS="${data_dir}/mit-csail/mit-csail.relations"
    STRATA_INTEL_BAG="${data_dir}/intel/intel.bag"
    STRATA_INTEL_RELATIONS="${data_dir}/intel/intel.relations"
    STRATA_SLAM_SCHEMA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/schemas")
  gtest_discover_tests(slam_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
