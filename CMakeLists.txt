cmake_minimum_required(VERSION 3.22)
project(strata VERSION 0.1.0 LANGUAGES CXX)

# Strata: plugin-based perception framework. One build for the framework, its plugins, tools,
# tests and benchmarks. See DESIGN.md (shared) for the contract and README.md for usage.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(STRATA_BUILD_TESTS "Build the GoogleTest suite and the test plugins" ON)
option(STRATA_BUILD_BENCH "Build the benchmarks" ON)
option(STRATA_BUILD_PLUGINS "Build the plugin families under plugins/" ON)
option(STRATA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(STRATA_FUZZ "Build the libFuzzer harnesses (clang; ASan and UBSan on everything)" OFF)

if(STRATA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(STRATA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "STRATA_FUZZ needs clang (CXX=clang++-14): libFuzzer is clang's")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  file(WRITE ${PROJECT_BINARY_DIR}/fuzzers.txt "")
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

include(GNUInstallDirs)

# strata_embed_schema(<var> <name>): generated/<name>_schema.h in the current binary folder holds
# schemas/<name>.schema.json as the string strata_schemas::<name>_schema
# (cmake/StrataEmbedSchemas.cmake); <var> is set to its path, to list among a target's sources.
function(strata_embed_schema var name)
  set(header ${CMAKE_CURRENT_BINARY_DIR}/generated/${name}_schema.h)
  set(schema ${PROJECT_SOURCE_DIR}/schemas/${name}.schema.json)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${header} -DINPUTS=${schema}
            -P ${PROJECT_SOURCE_DIR}/cmake/StrataEmbedSchemas.cmake
    DEPENDS ${schema} ${PROJECT_SOURCE_DIR}/cmake/StrataEmbedSchemas.cmake
    VERBATIM)
  set(${var} ${header} PARENT_SCOPE)
endfunction()
# Build tree mirrors the install tree, so the binary finds its plugins the same way in both:
#   bin/strata  and  lib/strata/plugins/*.so
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_BINDIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(STRATA_PLUGIN_SUBDIR ${CMAKE_INSTALL_LIBDIR}/strata/plugins)
set(STRATA_PLUGIN_BUILD_DIR ${PROJECT_BINARY_DIR}/${STRATA_PLUGIN_SUBDIR})
# Installed binaries find libstrata.so and each other relative to themselves.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};$ORIGIN/../..")

find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(valijson REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)  # strata sweep's results (Debian libsqlite3-dev)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(StrataPlugin)
include(StrataFuzz)

if(STRATA_BUILD_TESTS)
  # Before the subdirectories: plugin families build their own tests too.
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

add_subdirectory(framework)
# The file formats (readers beside writers) that plugins, tools and tests share.
add_subdirectory(formats)
# Every evaluation metric, used by the eval stages, `strata eval` and the tests.
add_subdirectory(metrics)
if(STRATA_BUILD_PLUGINS)
  add_subdirectory(plugins)
endif()
# After plugins: the simulator's tests read its logs back with the drivers' CARMEN reader.
add_subdirectory(tools)
if(STRATA_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(STRATA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(STRATA_FUZZ)
  get_property(fuzzers GLOBAL PROPERTY STRATA_FUZZERS)
  add_custom_target(fuzzers DEPENDS ${fuzzers})
endif()

install(DIRECTORY pipelines/ DESTINATION ${CMAKE_INSTALL_DATADIR}/strata/pipelines)
install(DIRECTORY schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/strata/schemas)
