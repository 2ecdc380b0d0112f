# The "cloud" plugin: point clouds from depth images (depth.to_cloud), PCL's voxel grid and
# statistical outlier filters (cloud.voxel_grid, cloud.outlier_removal), and a PCD/PLY writer
# (io.cloud_writer).
#
# PCL stays inside this plugin: only this file finds it, only the .cpp files include its headers
# (the stage headers include Strata's alone), and the core library links it privately, so no
# other target sees PCL's include directories or definitions. Only the components the stages
# use: common (the point types), filters (VoxelGrid, StatisticalOutlierRemoval, which pulls in
# kdtree and search) and io (PCD and PLY).
find_package(PCL 1.10 REQUIRED COMPONENTS common filters io)

add_library(strata_cloud_core STATIC depth_to_cloud.cpp cloud_filters.cpp cloud_writer.cpp)
set_target_properties(strata_cloud_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_cloud_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# PCL's include directories and definitions stay on this library's own sources. The libraries
# are linked as files, not as PCL's imported targets pcl_*: pcl_io's target drags in VTK's (the
# PCD/PLY code does not need them), and VTK's MPI target wants MPI::MPI_C, which a C++-only
# project cannot find, failing the whole build's generate step. The PCL libraries bring their
# own dependencies (DT_NEEDED). A static library's private links still reach the final link.
set(STRATA_PCL_LIBRARIES ${PCL_COMMON_LIBRARY} ${PCL_FILTERS_LIBRARY} ${PCL_IO_LIBRARY})
target_include_directories(strata_cloud_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(strata_cloud_core PRIVATE ${PCL_DEFINITIONS})
# strata::formats: AtomicFile (PCL writes the temporary, AtomicFile renames it).
target_link_libraries(strata_cloud_core PUBLIC strata::sdk PRIVATE strata::formats
                                                               ${STRATA_PCL_LIBRARIES})

set(cloud_schemas schemas/depth.to_cloud.json schemas/cloud.voxel_grid.json
                  schemas/cloud.outlier_removal.json schemas/io.cloud_writer.json)
# Each stage's spec() sits beside its class in the core library, which embeds the schemas; the
# plugin checks and installs the same files.
strata_embed_schemas(strata_cloud_core NAME strata_cloud SCHEMAS ${cloud_schemas})
strata_add_plugin(strata_cloud
  SOURCES plugin.cpp
  SCHEMAS ${cloud_schemas}
  LIBRARIES strata_cloud_core)

if(STRATA_BUILD_TESTS)
  add_executable(cloud_tests tests/depth_to_cloud_test.cpp tests/cloud_filters_test.cpp
                             tests/cloud_writer_test.cpp tests/cloud_schemas_test.cpp)
  target_include_directories(cloud_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  # The stages run under strata::testing::StageRunner (strata/testing.h), which applies their
  # schemas as `strata run` does; pcl_io reads the written files back as any PCL user would. (The
  # built library with its schemas: tests/built_plugins_test.cpp.)
  target_include_directories(cloud_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(cloud_tests PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(cloud_tests PRIVATE strata_cloud_core strata::testing
                        ${STRATA_PCL_LIBRARIES} GTest::gtest_main)
  target_compile_definitions(cloud_tests PRIVATE
    STRATA_CLOUD_SCHEMA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/schemas")
  gtest_discover_tests(cloud_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
