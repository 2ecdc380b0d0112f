# The "calib" family: laser-camera extrinsics from a triangular board (Lin et al., JISE 2012,
# section 2.3; after Li and Liu, IROS 2007).
#
# The algorithms are a plain static library, so the unit tests use them without the plugin
# loader: the board's segment in a scan (board_laser), its two slanted edges in the image
# (board_edges) and the Levenberg-Marquardt calibration over the board poses
# (triangle_calibration). Only the OpenCV modules the edge detector needs (core, imgproc); Ceres
# only in triangle_calibration.cpp, so neither reaches the headers of Ceres' users.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(Ceres REQUIRED)

add_library(strata_calib_core STATIC board_laser.cpp board_edges.cpp triangle_calibration.cpp)
set_target_properties(strata_calib_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_calib_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(strata_calib_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(strata_calib_core PUBLIC strata::sdk opencv_core opencv_imgproc
                      PRIVATE Ceres::ceres)

# The stage (calib.triangle, `strata calibrate`): the detectors and the solver over a capture,
# writing calibration.yaml, a report and a picture per pose (imgcodecs).
find_package(OpenCV REQUIRED COMPONENTS imgcodecs)
add_library(strata_calib_stages STATIC triangle_stage.cpp)
set_target_properties(strata_calib_stages PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_calib_stages PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_calib_stages PUBLIC strata_calib_core strata::formats opencv_imgcodecs)
strata_embed_schemas(strata_calib_stages NAME strata_calib SCHEMAS schemas/calib.triangle.json)
strata_add_plugin(strata_calib
  SOURCES plugin.cpp
  SCHEMAS schemas/calib.triangle.json
  LIBRARIES strata_calib_stages)

if(STRATA_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # Synthetic geometry only: scans, images and board poses made in the tests from known truth.
  add_executable(calib_tests tests/board_laser_test.cpp tests/board_edges_test.cpp
                             tests/triangle_calibration_test.cpp tests/calibration_chain_test.cpp)
  target_include_directories(calib_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(calib_tests PRIVATE strata_calib_core GTest::gtest_main)
  gtest_discover_tests(calib_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
