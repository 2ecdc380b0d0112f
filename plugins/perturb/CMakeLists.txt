# The "perturb" plugin: perturb.laser_odom, which perturbs a laser + odometry log in seeded,
# documented ways (docs/perturb.md) for robustness tests of laser SLAM front ends.
add_library(strata_perturb_core STATIC laser_odom_perturb.cpp)
set_target_properties(strata_perturb_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(strata_perturb_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_perturb_core PUBLIC strata::sdk)

set(perturb_schemas schemas/perturb.laser_odom.json)
strata_embed_schemas(strata_perturb_core NAME strata_perturb SCHEMAS ${perturb_schemas})

strata_add_plugin(strata_perturb
  SOURCES plugin.cpp
  SCHEMAS ${perturb_schemas}
  LIBRARIES strata_perturb_core)

if(STRATA_BUILD_TESTS)
  strata_add_plugin_test(perturb_tests SOURCES tests/perturb_stage_test.cpp
                         LIBRARIES strata_perturb_core TIMEOUT 120)
endif()
