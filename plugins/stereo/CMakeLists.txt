# The "stereo" plugin: the depth path of Lin et al. (JISE 2012), section 3.1 (stereo.bm,
# stereo.sgbm, depth.median_downsample, depth.height_filter).
#
# The matchers, filters and stages are a plain static library, so the unit tests and
# bench/stereo_bench use them without the plugin loader; the plugin adds only its descriptor and
# the embedded schemas. Only the OpenCV modules the matchers need: core, imgproc, calib3d.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)

add_library(strata_stereo_core STATIC stereo_matcher.cpp depth_filters.cpp stereo_stages.cpp)
set_target_properties(strata_stereo_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_stereo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(strata_stereo_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(strata_stereo_core PUBLIC strata::sdk opencv_core opencv_imgproc
                      opencv_calib3d)

set(stereo_schemas schemas/stereo.bm.json schemas/stereo.sgbm.json
                   schemas/depth.median_downsample.json schemas/depth.height_filter.json)
# Each stage's spec() sits beside its class and reads its schema from "strata_stereo_schemas.h".
strata_embed_schemas(strata_stereo_core NAME strata_stereo SCHEMAS ${stereo_schemas})
strata_add_plugin(strata_stereo
  SOURCES plugin.cpp
  SCHEMAS ${stereo_schemas}
  LIBRARIES strata_stereo_core)

if(STRATA_BUILD_TESTS)
  # The stage tests run each stage under strata::testing::StageRunner (its real schema).
  add_executable(stereo_tests tests/stereo_matcher_test.cpp tests/depth_filters_test.cpp
                              tests/stereo_stages_test.cpp)
  target_link_libraries(stereo_tests PRIVATE strata_stereo_core strata::testing GTest::gtest_main)
  # The matchers against the true disparity of a frame of the simulated paper room, read with
  # the drivers' reader; the true disparity PNG with imgcodecs. The room is rendered by a ctest
  # fixture (`strata sim` into the build tree) so that the test runs on every `scripts/test`.
  if(TARGET strata_drivers_core)
    find_package(OpenCV REQUIRED COMPONENTS imgcodecs)
    set(stereo_paper_room ${CMAKE_BINARY_DIR}/test_data/stereo_paper_room)
    add_executable(stereo_paper_room_tests tests/paper_room_test.cpp)
    target_include_directories(stereo_paper_room_tests PRIVATE
                               ${PROJECT_SOURCE_DIR}/plugins/drivers/tests)
    target_link_libraries(stereo_paper_room_tests PRIVATE strata_stereo_core strata_drivers_core
                          opencv_imgcodecs GTest::gtest_main)
    target_compile_definitions(stereo_paper_room_tests PRIVATE
      STRATA_PAPER_ROOM="${stereo_paper_room}")
    add_test(NAME StereoPaperRoomRender
             COMMAND sh -c "rm -rf '${stereo_paper_room}' && '$<TARGET_FILE:strata>' sim '${PROJECT_SOURCE_DIR}/scenes/paper_room.yaml' '${stereo_paper_room}'")
    set_tests_properties(StereoPaperRoomRender PROPERTIES FIXTURES_SETUP stereo_paper_room
                         TIMEOUT 300)
    gtest_discover_tests(stereo_paper_room_tests DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 120 FIXTURES_REQUIRED stereo_paper_room)
  endif()
  gtest_discover_tests(stereo_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
  # The matchers on the Middlebury pairs of ../shared/data (skipped where the data is absent).
  find_package(OpenCV REQUIRED COMPONENTS imgcodecs)
  add_executable(stereo_middlebury_tests tests/middlebury_test.cpp)
  target_link_libraries(stereo_middlebury_tests PRIVATE strata_stereo_core opencv_imgcodecs
                        GTest::gtest_main)
  target_compile_definitions(stereo_middlebury_tests PRIVATE
    STRATA_MIDDLEBURY_DIR="${PROJECT_SOURCE_DIR}/../shared/data/middlebury")
  gtest_discover_tests(stereo_middlebury_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
