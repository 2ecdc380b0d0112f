# The "mapping" plugin: occupancy grids (map.grid2d, map.stereo_grid2d), their fusion
# (map.max_fuse), and the 3D octree (map.octomap3d, OctoMap) with its projection
# (map.octomap_project). The grid, the scan and stereo inserters and the stages are plain classes in a
# static library, reusable by the unit tests.
add_library(strata_mapping_core STATIC log_odds_grid_2d.cpp grid_params.cpp laser_scan_inserter_2d.cpp
                                       grid2d_mapper.cpp stereo_model.cpp stereo_inserter_2d.cpp
                                       stereo_grid2d_mapper.cpp max_fuse.cpp
                                       octree_inserter_3d.cpp octomap3d_mapper.cpp
                                       octomap_project.cpp)
set_target_properties(strata_mapping_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_mapping_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(octomap REQUIRED)
target_include_directories(strata_mapping_core SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(strata_mapping_core PUBLIC strata::sdk ${OCTOMAP_LIBRARIES})

strata_add_plugin(strata_mapping
  SOURCES plugin.cpp
  SCHEMAS schemas/map.grid2d.json schemas/map.stereo_grid2d.json schemas/map.max_fuse.json
          schemas/map.octomap3d.json schemas/map.octomap_project.json
  LIBRARIES strata_mapping_core)

if(STRATA_BUILD_TESTS)
  add_executable(mapping_tests tests/log_odds_grid_2d_test.cpp
                               tests/laser_scan_inserter_2d_test.cpp tests/grid2d_mapper_test.cpp
                               tests/stereo_grid2d_test.cpp tests/max_fuse_test.cpp
                               tests/octomap3d_test.cpp)
  # The fake StageContext is shared with the drivers tests.
  target_include_directories(mapping_tests PRIVATE ${PROJECT_SOURCE_DIR}/plugins/drivers/tests)
  target_link_libraries(mapping_tests PRIVATE strata_mapping_core GTest::gtest_main)
  target_compile_definitions(mapping_tests PRIVATE
    STRATA_MAPPING_SCHEMA="${CMAKE_CURRENT_SOURCE_DIR}/schemas/map.grid2d.json"
    STRATA_STEREO_GRID_SCHEMA="${CMAKE_CURRENT_SOURCE_DIR}/schemas/map.stereo_grid2d.json")
  gtest_discover_tests(mapping_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
