# strata_formats: the file formats Strata reads and writes, each reader beside its writer, and
# the relations metric scored against one of them. Plugins, tools and tests link this one
# library, so that a format is parsed by one set of rules everywhere (issue #12):
#   time_text.h         decimal seconds <-> int64 ns (CARMEN, TUM, relations, times.txt)
#   field_lines.h       whitespace-separated records with "FILE:LINE: reason" errors
#   tum.h               TUM trajectories
#   relations.h         relations files (Kümmerle et al. 2009)
#   relations_metric.h  the relations metric
#   carmen.h            CARMEN logs (ODOM, FLASER, RLASER, ROBOTLASER1; plain or gzip)
#   rosbag.h            ROS1 bags 2.0, the container (in strata_formats_rosbag, below)
#   map_server.h        ROS map_server maps (YAML + binary PGM, trinary / scale), as grids
#   calibration_yaml.h  a dataset's calibration.yaml (stereo intrinsics, laser-to-camera)
#   atomic_file.h       files written to a temporary and renamed: whole or not at all
# Static and position-independent: the plugins (shared modules) link it as well as the `strata`
# binary. Internal: out-of-tree plugins build against the SDK alone, so it is neither installed
# nor exported (framework/CMakeLists.txt installs the SDK).
add_library(strata_formats STATIC src/time_text.cpp src/field_lines.cpp src/tum.cpp
                                  src/relations.cpp src/relations_metric.cpp
                                  src/image_header.cpp)
add_library(strata::formats ALIAS strata_formats)
set_target_properties(strata_formats PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_formats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(strata_formats PUBLIC strata::sdk)
# CARMEN logs: zlib reads gzip logs (and passes plain ones through).
find_package(ZLIB REQUIRED)
target_sources(strata_formats PRIVATE src/carmen.cpp)
target_link_libraries(strata_formats PRIVATE ZLIB::ZLIB)
# map_server maps and calibration.yaml: yaml-cpp, which the runtime links already (pipelines),
# so the `strata` binary gains no dependency; the PGM is read and written here, not through
# OpenCV. src/yaml_fields.h (internal) locates their errors at FILE:LINE: key.
target_sources(strata_formats PRIVATE src/atomic_file.cpp src/yaml_fields.cpp src/map_server.cpp
                                      src/calibration_yaml.cpp)
target_link_libraries(strata_formats PRIVATE yaml-cpp)

# strata_formats_rosbag: the ROS bag container (rosbag.h), apart so that only what reads or
# writes bags links bzip2 and lz4 (ROS writes LZ4 frames). Message payloads are decoded by
# their user (plugins/drivers/rosbag_decode.h).
find_package(BZip2 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
add_library(strata_formats_rosbag STATIC src/rosbag.cpp)
add_library(strata::formats_rosbag ALIAS strata_formats_rosbag)
set_target_properties(strata_formats_rosbag PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_formats_rosbag PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(strata_formats_rosbag PUBLIC strata::sdk PRIVATE BZip2::BZip2 PkgConfig::LZ4)

if(STRATA_BUILD_TESTS)
  add_executable(formats_tests tests/time_text_test.cpp tests/field_lines_test.cpp
                               tests/tum_test.cpp tests/relations_test.cpp
                               tests/relations_metric_test.cpp tests/image_header_test.cpp)
  target_link_libraries(formats_tests PRIVATE strata_formats GTest::gtest_main)
  target_include_directories(formats_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  # The published relations files parse whole (data outside the repository, see
  # ../shared/data/README.md).
  set(data_dir ${PROJECT_SOURCE_DIR}/../shared/data)
  target_compile_definitions(formats_tests PRIVATE
    STRATA_MIT_CSAIL_RELATIONS="${data_dir}/mit-csail/mit-csail.relations"
    STRATA_INTEL_RELATIONS="${data_dir}/intel/intel.relations")
  # CARMEN and bag round trips; the real logs and the Intel bag read whole (zlib writes the
  # gzip logs of the reader's tests).
  target_sources(formats_tests PRIVATE tests/carmen_test.cpp tests/rosbag_test.cpp)
  target_link_libraries(formats_tests PRIVATE strata_formats_rosbag ZLIB::ZLIB)
  target_compile_definitions(formats_tests PRIVATE
    STRATA_MIT_CSAIL_CLF="${data_dir}/mit-csail/mit-csail.clf"
    STRATA_CARMEN_VARIANTS_DIR="${data_dir}/carmen-variants"
    STRATA_INTEL_BAG="${data_dir}/intel/intel.bag")
  # map_server, calibration.yaml and atomic-file round trips.
  target_sources(formats_tests PRIVATE tests/atomic_file_test.cpp tests/map_server_test.cpp
                                       tests/calibration_yaml_test.cpp)
  gtest_discover_tests(formats_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()

# libFuzzer harnesses (cmake/StrataFuzz.cmake; inputs in fuzz/NAME/).
strata_add_fuzzer(carmen SOURCES fuzz/carmen_fuzz.cpp LIBRARIES strata_formats MAX_LEN 65536)
strata_add_fuzzer(rosbag SOURCES fuzz/rosbag_fuzz.cpp LIBRARIES strata_formats_rosbag
                  DICT fuzz/rosbag/rosbag.dict MAX_LEN 65536)
strata_add_fuzzer(text_formats SOURCES fuzz/text_formats_fuzz.cpp LIBRARIES strata_formats)
strata_add_fuzzer(map_calibration SOURCES fuzz/map_calibration_fuzz.cpp LIBRARIES strata_formats
                  DICT fuzz/map_calibration/pgm.dict MAX_LEN 65536)
strata_add_fuzzer(image_header SOURCES fuzz/image_header_fuzz.cpp LIBRARIES strata_formats)
