# Four plugins the loader must survive, built against the SDK as a third party builds one:
# out of tree in CI (find_package(strata) against the install, .ci/run), and in Strata's own
# build for the CLI tests (tests/sdk_fixtures_test.cpp). Each holds one stage type,
# fixture.<what>, broken in one way:
#   fixture_string_abi    another C++ string ABI (-D_GLIBCXX_USE_CXX11_ABI=0)
#   fixture_other_abi     built for Strata's previous plugin ABI (2)
#   fixture_bad_schema    a params schema that is not JSON (the build's check skipped)
#   fixture_abort_on_load aborts when `strata` loads it (not when its manifest is built)
# With them beside the real plugins, `strata plugins`, `validate`, `describe` and runs that do
# not use them succeed, naming each refused library; a run that uses one exits 2 naming it.
cmake_minimum_required(VERSION 3.22)
project(strata_sdk_fixtures LANGUAGES CXX)

if(NOT TARGET strata::sdk)
  find_package(strata CONFIG REQUIRED)
endif()
if(NOT DEFINED STRATA_FIXTURE_DIR)
  set(STRATA_FIXTURE_DIR ${CMAKE_CURRENT_BINARY_DIR}/plugins)
endif()

function(strata_fixture name type)
  cmake_parse_arguments(F "SKIP_SCHEMA_CHECK" "" "SCHEMAS;DEFINITIONS" ${ARGN})
  set(extra "")
  if(F_SKIP_SCHEMA_CHECK)
    set(extra SKIP_SCHEMA_CHECK)
  endif()
  strata_add_plugin(${name} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fixture.cpp
    SCHEMAS ${F_SCHEMAS} OUTPUT_DIRECTORY ${STRATA_FIXTURE_DIR} NO_INSTALL ${extra})
  target_compile_definitions(${name} PRIVATE STRATA_FIXTURE_TYPE="${type}" ${F_DEFINITIONS})
endfunction()

strata_fixture(fixture_string_abi fixture.string_abi DEFINITIONS _GLIBCXX_USE_CXX11_ABI=0)
strata_fixture(fixture_other_abi fixture.other_abi DEFINITIONS STRATA_PLUGIN_ABI_VERSION=2)
strata_fixture(fixture_bad_schema fixture.bad_schema SKIP_SCHEMA_CHECK
  SCHEMAS ${CMAKE_CURRENT_SOURCE_DIR}/schemas/fixture.bad_schema.json
  DEFINITIONS STRATA_FIXTURE_SCHEMA_HEADER="fixture_bad_schema_schemas.h"
              STRATA_FIXTURE_SCHEMA=strata_schemas::fixture_bad_schema)
strata_fixture(fixture_abort_on_load fixture.abort_on_load DEFINITIONS STRATA_FIXTURE_ABORT_ON_LOAD)

add_custom_target(sdk_fixtures DEPENDS fixture_string_abi fixture_other_abi fixture_bad_schema
                                       fixture_abort_on_load)
