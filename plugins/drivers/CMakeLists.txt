# The "drivers" plugin: stages that play recorded sensor data (driver.carmen).
find_package(ZLIB REQUIRED)

# The reader and the stage are plain classes in a static library, so the unit tests use them
# without the plugin loader; the plugin adds only its descriptor and embedded schema.
add_library(strata_drivers_core STATIC carmen_reader.cpp carmen_driver.cpp)
set_target_properties(strata_drivers_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_drivers_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_drivers_core PUBLIC strata::sdk ZLIB::ZLIB)

strata_add_plugin(strata_drivers
  SOURCES plugin.cpp
  SCHEMAS schemas/driver.carmen.json
  LIBRARIES strata_drivers_core)

if(STRATA_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
  add_executable(drivers_tests tests/carmen_reader_test.cpp tests/carmen_driver_test.cpp)
  target_include_directories(drivers_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(drivers_tests PRIVATE strata_drivers_core GTest::gtest_main)
  # Real logs live outside the repository (see ../shared/data/README.md).
  set(data_dir ${PROJECT_SOURCE_DIR}/../shared/data)
  target_compile_definitions(drivers_tests PRIVATE
    STRATA_MIT_CSAIL_CLF="${data_dir}/mit-csail/mit-csail.clf"
    STRATA_MIT_CSAIL_RELATIONS="${data_dir}/mit-csail/mit-csail.relations"
    STRATA_CARMEN_VARIANTS_DIR="${data_dir}/carmen-variants"
    STRATA_DRIVERS_SCHEMA="${CMAKE_CURRENT_SOURCE_DIR}/schemas/driver.carmen.json")
  gtest_discover_tests(drivers_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
