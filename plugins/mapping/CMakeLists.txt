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
# Each stage's spec() sits beside its class and reads its schema from "strata_mapping_schemas.h".
set(mapping_schemas schemas/map.grid2d.json schemas/map.stereo_grid2d.json
                    schemas/map.max_fuse.json schemas/map.octomap3d.json
                    schemas/map.octomap_project.json)
strata_embed_schemas(strata_mapping_core NAME strata_mapping SCHEMAS ${mapping_schemas})

strata_add_plugin(strata_mapping
  SOURCES plugin.cpp
  SCHEMAS ${mapping_schemas}
  LIBRARIES strata_mapping_core)

if(STRATA_BUILD_TESTS)
  # The stage tests run each stage under strata::testing::StageRunner (its real schema).
  add_executable(mapping_tests tests/log_odds_grid_2d_test.cpp
                               tests/laser_scan_inserter_2d_test.cpp tests/grid2d_mapper_test.cpp
                               tests/stereo_grid2d_test.cpp tests/max_fuse_test.cpp
                               tests/octomap3d_test.cpp tests/schema_defaults_test.cpp)
  target_link_libraries(mapping_tests PRIVATE strata_mapping_core strata::testing
                                              GTest::gtest_main)
  gtest_discover_tests(mapping_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
