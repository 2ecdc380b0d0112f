# strata_formats: the file formats Strata reads and writes, each reader beside its writer, and
# the relations metric scored against one of them. Plugins, tools and tests link this one
# library, so that a format is parsed by one set of rules everywhere (issue #12):
#   time_text.h         decimal seconds <-> int64 ns (CARMEN, TUM, relations, times.txt)
#   field_lines.h       whitespace-separated records with "FILE:LINE: reason" errors
#   tum.h               TUM trajectories
#   relations.h         relations files (Kümmerle et al. 2009)
#   relations_metric.h  the relations metric
# Static and position-independent: the plugins (shared modules) link it as well as the `strata`
# binary. Internal: out-of-tree plugins build against the SDK alone, so it is neither installed
# nor exported (framework/CMakeLists.txt installs the SDK).
add_library(strata_formats STATIC src/time_text.cpp src/field_lines.cpp src/tum.cpp
                                  src/relations.cpp src/relations_metric.cpp)
add_library(strata::formats ALIAS strata_formats)
set_target_properties(strata_formats PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_formats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(strata_formats PUBLIC strata::sdk)

if(STRATA_BUILD_TESTS)
  add_executable(formats_tests tests/time_text_test.cpp tests/field_lines_test.cpp
                               tests/tum_test.cpp tests/relations_test.cpp
                               tests/relations_metric_test.cpp)
  target_link_libraries(formats_tests PRIVATE strata_formats GTest::gtest_main)
  target_include_directories(formats_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  # The published relations files parse whole (data outside the repository, see
  # ../shared/data/README.md).
  set(data_dir ${PROJECT_SOURCE_DIR}/../shared/data)
  target_compile_definitions(formats_tests PRIVATE
    STRATA_MIT_CSAIL_RELATIONS="${data_dir}/mit-csail/mit-csail.relations"
    STRATA_INTEL_RELATIONS="${data_dir}/intel/intel.relations")
  gtest_discover_tests(formats_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
