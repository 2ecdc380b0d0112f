# Framework tests. Test-only plugins land outside the default search path:
# tests point STRATA_PLUGIN_PATH at them explicitly.
set(STRATA_TEST_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/plugins)
set(STRATA_BROKEN_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/plugins_broken)
set(STRATA_FIXTURE_DIR ${PROJECT_BINARY_DIR}/tests/sdk_fixtures/plugins)
add_subdirectory(plugins)
add_subdirectory(plugins_broken)
add_subdirectory(sdk_fixtures)  # also built out of tree against the install by .ci/run

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(framework_tests ${test_sources})
# bzip2: CliTest writes a bzip2 "bomb" (512 MiB of zeros in a few KB) for a bag chunk.
find_package(BZip2 REQUIRED)
target_link_libraries(framework_tests PRIVATE strata_runtime strata_testing GTest::gtest_main GTest::gmock
                                              BZip2::BZip2)
target_include_directories(framework_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(framework_tests PRIVATE
  STRATA_TEST_PLUGIN_DIR="${STRATA_TEST_PLUGIN_DIR}"
  STRATA_BROKEN_PLUGIN_DIR="${STRATA_BROKEN_PLUGIN_DIR}"
  STRATA_FIXTURE_DIR="${STRATA_FIXTURE_DIR}"
  STRATA_PLUGIN_BUILD_DIR="${STRATA_PLUGIN_BUILD_DIR}"
  STRATA_BINARY="$<TARGET_FILE:strata>"
  STRATA_MANIFEST_TOOL="$<TARGET_FILE:strata_plugin_manifest>"
  STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  STRATA_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  STRATA_HAVE_PLUGINS=$<BOOL:${STRATA_BUILD_PLUGINS}>)
add_dependencies(framework_tests strata test_plugins sdk_fixtures)
if(STRATA_BUILD_PLUGINS)
  # BuiltPlugins.*: every library of the build as `strata` loads it.
  add_dependencies(framework_tests strata_cloud strata_drivers strata_eval_plugin strata_io
                                   strata_mapping strata_slam strata_stereo)
endif()
gtest_discover_tests(framework_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# strata sweep end to end (tests/sweep): runs the laser SLAM pipeline over rendered scenes, so
# it needs the plugins and the simulator; not part of framework_tests (the sanitizer build).
if(STRATA_BUILD_PLUGINS)
  add_executable(sweep_tests sweep/sweep_test.cpp)
  target_link_libraries(sweep_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json
                                            SQLite::SQLite3)
  target_include_directories(sweep_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(sweep_tests PRIVATE
    STRATA_BINARY="$<TARGET_FILE:strata>"
    STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STRATA_HAVE_PLUGINS=1)
  add_dependencies(sweep_tests strata strata_drivers strata_slam strata_mapping strata_io
                               strata_eval_plugin)
  gtest_discover_tests(sweep_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()
