# The "io" plugin: stages that write results (io.trajectory_writer, io.map_writer,
# io.octomap_writer). The formats they write (TUM, map_server maps) and the atomic file writes
# are strata::formats' (formats/); io.map_writer's PNG render is OpenCV's, so OpenCV stays here.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_library(strata_io_core STATIC trajectory_writer.cpp map_writer.cpp octomap_writer.cpp)
set_target_properties(strata_io_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_io_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_io_core PUBLIC strata::sdk
                                     PRIVATE strata::formats opencv_core opencv_imgcodecs)
target_include_directories(strata_io_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
find_package(octomap REQUIRED)
target_include_directories(strata_io_core SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(strata_io_core PUBLIC ${OCTOMAP_LIBRARIES})

# Each stage's spec() sits beside its class in the core library, which embeds the schemas; the
# plugin checks and installs the same files.
set(io_schemas schemas/io.trajectory_writer.json schemas/io.map_writer.json
               schemas/io.octomap_writer.json)
strata_embed_schemas(strata_io_core NAME strata_io SCHEMAS ${io_schemas})

strata_add_plugin(strata_io
  SOURCES plugin.cpp
  SCHEMAS ${io_schemas}
  LIBRARIES strata_io_core)

if(STRATA_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
  add_executable(io_tests tests/trajectory_writer_test.cpp tests/map_writer_test.cpp
                          tests/octomap_writer_test.cpp tests/io_defaults_test.cpp)
  # The stages run under strata::testing::StageRunner (strata/testing.h); yaml-cpp and OpenCV
  # read the written maps back as map_server and a viewer would.
  target_link_libraries(io_tests PRIVATE strata_io_core strata::testing yaml-cpp opencv_core
                                         opencv_imgcodecs GTest::gtest_main)
  target_include_directories(io_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(io_tests PRIVATE
    STRATA_IO_SCHEMA="${CMAKE_CURRENT_SOURCE_DIR}/schemas/io.trajectory_writer.json"
    STRATA_MAP_WRITER_SCHEMA="${CMAKE_CURRENT_SOURCE_DIR}/schemas/io.map_writer.json")
  gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
