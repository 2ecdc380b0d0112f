# libstrata: the SDK that plugins link (messages, stage API, pose buffer).
add_library(strata_sdk SHARED src/pose_buffer.cpp)
add_library(strata::sdk ALIAS strata_sdk)
set_target_properties(strata_sdk PROPERTIES OUTPUT_NAME strata EXPORT_NAME sdk
                                            VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(strata_sdk PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(strata_sdk PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen spdlog::spdlog)
target_compile_features(strata_sdk PUBLIC cxx_std_17)

# The runtime: plugin loading, pipeline files, executor. Internal (not installed as API).
strata_embed_schema(pipeline_schema_header pipeline)
# strata_config: YAML with source positions, JSON Schema checks with located messages, "did you
# mean" distances: what the runtime (pipeline files, params), the simulator (scene files) and
# StageRunner share. Its headers are in config/, not in the runtime's private src/.
add_library(strata_config STATIC config/param_schema.cpp config/yaml_json.cpp
                                 config/edit_distance.cpp)
set_target_properties(strata_config PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(strata_config PUBLIC config)
target_link_libraries(strata_config PUBLIC nlohmann_json::nlohmann_json PRIVATE yaml-cpp valijson)

file(GLOB runtime_sources CONFIGURE_DEPENDS src/*.cpp)
list(REMOVE_ITEM runtime_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/pose_buffer.cpp)
add_library(strata_runtime STATIC ${runtime_sources} ${pipeline_schema_header})
target_include_directories(strata_runtime PUBLIC src ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(strata_runtime PUBLIC strata_sdk strata_config yaml-cpp valijson Boost::filesystem
                                            ${CMAKE_DL_LIBS} Threads::Threads)
target_compile_definitions(strata_runtime PUBLIC BOOST_DLL_USE_STD_FS
  STRATA_VERSION="${PROJECT_VERSION}" STRATA_PLUGIN_SUBDIR="${STRATA_PLUGIN_SUBDIR}")

# strata_sweep: `strata sweep` (sweep files, the results database, the local and planned routes).
strata_embed_schema(sweep_schema_header sweep)
add_library(strata_sweep STATIC sweep/sweep_file.cpp sweep/sweep_db.cpp sweep/sweep_command.cpp
                                ${sweep_schema_header})
target_include_directories(strata_sweep PUBLIC sweep)
target_link_libraries(strata_sweep PUBLIC strata_runtime SQLite::SQLite3)

file(GLOB cli_sources CONFIGURE_DEPENDS cli/*.cpp)
add_executable(strata ${cli_sources})
target_link_libraries(strata PRIVATE strata_runtime strata_sweep CLI11::CLI11)
# `strata sim` and `strata eval` run bin/strata-sim and bin/strata-eval (tools/).

# strata::testing: StageRunner (strata/testing.h), for unit tests of stages in tree and out of
# tree. Static, with the runtime's schema checks compiled in (valijson stays a build-time
# dependency of Strata, not of plugins).
add_library(strata_testing STATIC testing/stage_runner.cpp config/param_schema.cpp
                                  config/edit_distance.cpp)
add_library(strata::testing ALIAS strata_testing)
set_target_properties(strata_testing PROPERTIES EXPORT_NAME testing POSITION_INDEPENDENT_CODE ON)
target_include_directories(strata_testing PRIVATE config
  $<TARGET_PROPERTY:valijson,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(strata_testing PUBLIC strata_sdk)

# strata-plugin-manifest: the build step of strata_add_plugin() that stores a plugin's manifest
# in the library and checks its schemas (cmake/StrataPlugin.cmake). Installed with the SDK, so
# that out-of-tree plugins get the same checks.
add_executable(strata_plugin_manifest manifest/plugin_manifest.cpp)
target_link_libraries(strata_plugin_manifest PRIVATE strata_runtime ${CMAKE_DL_LIBS})
set_target_properties(strata_plugin_manifest PROPERTIES OUTPUT_NAME strata-plugin-manifest
                                                        EXPORT_NAME plugin_manifest)

# Install: the binary, the SDK library and headers, and a CMake package so that
# out-of-tree plugins build with find_package(strata CONFIG) and strata_add_plugin().
install(TARGETS strata RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS strata_plugin_manifest EXPORT strataTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS strata_testing EXPORT strataTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS strata_sdk EXPORT strataTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/strata DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/strata)
install(EXPORT strataTargets NAMESPACE strata:: DESTINATION ${cmake_dir})
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/strataConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/strataConfig.cmake INSTALL_DESTINATION ${cmake_dir}
  PATH_VARS STRATA_PLUGIN_SUBDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/strataConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/strataConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/strataConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/StrataPlugin.cmake
              ${PROJECT_SOURCE_DIR}/cmake/StrataEmbedSchemas.cmake
        DESTINATION ${cmake_dir})

# libFuzzer harnesses (cmake/StrataFuzz.cmake; inputs in fuzz/NAME/).
strata_add_fuzzer(pipeline SOURCES fuzz/pipeline_fuzz.cpp LIBRARIES strata_runtime)
strata_add_fuzzer(sweep SOURCES fuzz/sweep_fuzz.cpp LIBRARIES strata_sweep)
