# The "drivers" plugin: stages that play recorded sensor data (driver.carmen,
# driver.stereo_sequence, driver.dataset).
# Only the modules the stereo readers need: decoding PNGs and converting colour to grey.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)

# The stages are plain classes in a static library, so the unit tests use them without the
# plugin loader; the plugin adds only its descriptor and embedded schema. The file formats they
# read (CARMEN logs, the ROS bag container, calibration.yaml) are strata::formats' (formats/).
add_library(strata_drivers_core STATIC carmen_driver.cpp
  stereo_sequence.cpp stereo_sequence_driver.cpp
  laser_odom_source.cpp dataset_driver.cpp true_depth.cpp)
set_target_properties(strata_drivers_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_drivers_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# strata::formats: stamps, TUM (dataset_driver.h holds its poses), CARMEN logs, calibration.yaml.
target_link_libraries(strata_drivers_core PUBLIC strata::sdk strata::formats
  opencv_core opencv_imgcodecs opencv_imgproc)
# driver.rosbag: the bag container is strata::formats_rosbag's (bz2 and lz4 chunks); the
# payloads are decoded here (rosbag_decode.h; png/jpeg CompressedImage through OpenCV).
target_sources(strata_drivers_core PRIVATE rosbag_decode.cpp rosbag_driver.cpp)
target_link_libraries(strata_drivers_core PUBLIC strata::formats_rosbag
  PRIVATE opencv_core opencv_imgcodecs)

# Each stage's spec() sits beside its class in the core library, which embeds the schemas; the
# plugin checks and installs the same files.
set(drivers_schemas schemas/driver.carmen.json schemas/driver.stereo_sequence.json
                    schemas/driver.dataset.json schemas/driver.rosbag.json)
strata_embed_schemas(strata_drivers_core NAME strata_drivers SCHEMAS ${drivers_schemas})

strata_add_plugin(strata_drivers
  SOURCES plugin.cpp
  SCHEMAS ${drivers_schemas}
  LIBRARIES strata_drivers_core)

if(STRATA_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
  add_executable(drivers_tests tests/carmen_driver_test.cpp
    tests/stereo_sequence_test.cpp tests/dataset_test.cpp
    tests/driver_defaults_test.cpp)
  target_sources(drivers_tests PRIVATE tests/rosbag_decode_test.cpp tests/rosbag_driver_test.cpp)
  target_include_directories(drivers_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests
                                               ${PROJECT_SOURCE_DIR}/tests/support)
  # The stages run under strata::testing::StageRunner (strata/testing.h).
  target_link_libraries(drivers_tests PRIVATE strata_drivers_core strata::testing
                        GTest::gtest_main)
  # Real logs live outside the repository (see ../shared/data/README.md).
  set(data_dir ${PROJECT_SOURCE_DIR}/../shared/data)
  target_compile_definitions(drivers_tests PRIVATE
    STRATA_MIT_CSAIL_CLF="${data_dir}/mit-csail/mit-csail.clf"
    STRATA_CARMEN_VARIANTS_DIR="${data_dir}/carmen-variants"
    STRATA_MIDDLEBURY_DIR="${data_dir}/middlebury"
    STRATA_DRIVERS_SCHEMA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/schemas"
    STRATA_DRIVERS_SCHEMA="${CMAKE_CURRENT_SOURCE_DIR}/schemas/driver.carmen.json")
  target_compile_definitions(drivers_tests PRIVATE
    STRATA_INTEL_BAG="${data_dir}/intel/intel.bag"
    STRATA_INTEL_RELATIONS="${data_dir}/intel/intel.relations"
    STRATA_ROSBAG_SCHEMA="${CMAKE_CURRENT_SOURCE_DIR}/schemas/driver.rosbag.json")
  gtest_discover_tests(drivers_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
