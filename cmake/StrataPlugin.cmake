# strata_add_plugin(<name> SOURCES <src>... [SCHEMAS <file.json>...] [LIBRARIES <lib>...]
#                   [OUTPUT_DIRECTORY <dir>] [NO_INSTALL] [NO_MANIFEST] [SKIP_SCHEMA_CHECK])
#
# Builds a Strata plugin: a shared library loaded at run time by `strata`.
# Each JSON Schema file in SCHEMAS is checked (strict JSON, and compiled as the runtime compiles
# it: an error names the file and line) and embedded into the library; a source file of the
# plugin includes "<name>_schemas.h" and reads the file `stereo.bm.json` as
# `strata_schemas::stereo_bm` (non-alphanumerics become underscores).
#
# After linking, the plugin's manifest (its stage specs as JSON, from its own
# strata_plugin_manifest()) is checked and stored in the library's `strata_manifest` section
# (strata-plugin-manifest, then objcopy): `strata plugins`, `describe`, `validate` and `graph`
# read it from there without loading the library. NO_MANIFEST and SKIP_SCHEMA_CHECK exist for
# the loader's test fixtures (a library without a manifest, one with a schema the runtime must
# refuse); a real plugin needs neither.
#
# In the Strata build the library lands in the build's plugin directory and is
# installed to the install's; out of tree (find_package(strata CONFIG)) it lands
# in ${CMAKE_CURRENT_BINARY_DIR}/plugins unless OUTPUT_DIRECTORY says otherwise:
# point STRATA_PLUGIN_PATH there, or install it into STRATA_PLUGIN_INSTALL_DIR.

set(_STRATA_PLUGIN_MODULE_DIR "${CMAKE_CURRENT_LIST_DIR}")

# _strata_schema_header(<target> <header> <what> [SKIP_SCHEMA_CHECK] SCHEMAS <file.json>...)
# The one rule behind strata_add_plugin's and strata_embed_schemas' headers: checks the schema
# files (strata-plugin-manifest --check-schemas: strict JSON, compiled as the runtime compiles
# them, errors naming file and line), then embeds them into <header>, a source of <target>.
function(_strata_schema_header target header what)
  cmake_parse_arguments(H "SKIP_SCHEMA_CHECK" "" "SCHEMAS" ${ARGN})
  # In Strata's own build the tool is a target of this project; out of tree, the installed one.
  if(TARGET strata_plugin_manifest)
    set(manifest_tool strata_plugin_manifest)
  else()
    set(manifest_tool strata::plugin_manifest)
  endif()
  set(abs_schemas "")
  foreach(s IN LISTS H_SCHEMAS)
    get_filename_component(a "${s}" ABSOLUTE)
    list(APPEND abs_schemas "${a}")
  endforeach()
  set(check_command "")
  if(abs_schemas AND NOT H_SKIP_SCHEMA_CHECK)
    set(check_command COMMAND ${manifest_tool} --check-schemas ${abs_schemas})
  endif()
  add_custom_command(
    OUTPUT "${header}"
    ${check_command}
    COMMAND ${CMAKE_COMMAND} "-DOUTPUT=${header}" "-DINPUTS=${abs_schemas}"
            -P "${_STRATA_PLUGIN_MODULE_DIR}/StrataEmbedSchemas.cmake"
    DEPENDS ${abs_schemas} "${_STRATA_PLUGIN_MODULE_DIR}/StrataEmbedSchemas.cmake"
    COMMENT "Checking and embedding the schemas of ${what}"
    VERBATIM)
  target_sources(${target} PRIVATE "${header}")
endfunction()

function(strata_add_plugin name)
  cmake_parse_arguments(P "NO_INSTALL;NO_MANIFEST;SKIP_SCHEMA_CHECK" "OUTPUT_DIRECTORY"
                        "SOURCES;SCHEMAS;LIBRARIES" ${ARGN})
  # In Strata's own build the tool is a target of this project; out of tree, the installed one.
  if(TARGET strata_plugin_manifest)
    set(manifest_tool strata_plugin_manifest)
  else()
    set(manifest_tool strata::plugin_manifest)
  endif()
  if(NOT P_SOURCES)
    message(FATAL_ERROR "strata_add_plugin(${name}): SOURCES is required")
  endif()
  add_library(${name} MODULE ${P_SOURCES})
  set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/${name}_generated")
  set(header "${gen_dir}/${name}_schemas.h")
  set(skip "")
  if(P_SKIP_SCHEMA_CHECK)
    set(skip SKIP_SCHEMA_CHECK)
  endif()
  _strata_schema_header(${name} "${header}" "plugin ${name}" ${skip} SCHEMAS ${P_SCHEMAS})
  set(abs_schemas "")
  foreach(s IN LISTS P_SCHEMAS)
    get_filename_component(a "${s}" ABSOLUTE)
    list(APPEND abs_schemas "${a}")
  endforeach()
  target_include_directories(${name} PRIVATE "${gen_dir}")
  # For strata_add_plugin_test(... PLUGIN ${name}).
  set(abs_sources "")
  foreach(src IN LISTS P_SOURCES)
    get_filename_component(a "${src}" ABSOLUTE)
    list(APPEND abs_sources "${a}")
  endforeach()
  set_target_properties(${name} PROPERTIES STRATA_PLUGIN_SOURCES "${abs_sources};${header}"
                                           STRATA_PLUGIN_GENERATED_DIR "${gen_dir}"
                                           STRATA_PLUGIN_LIBRARIES "${P_LIBRARIES}")
  target_link_libraries(${name} PRIVATE strata::sdk ${P_LIBRARIES})
  set_target_properties(${name} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                                           VISIBILITY_INLINES_HIDDEN ON)
  if(P_OUTPUT_DIRECTORY)
    set(out "${P_OUTPUT_DIRECTORY}")
  elseif(DEFINED STRATA_PLUGIN_BUILD_DIR)
    set(out "${STRATA_PLUGIN_BUILD_DIR}")
  else()
    set(out "${CMAKE_CURRENT_BINARY_DIR}/plugins")
  endif()
  set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${out}")
  if(NOT P_NO_MANIFEST)
    if(NOT CMAKE_OBJCOPY)
      message(FATAL_ERROR "strata_add_plugin(${name}): no objcopy found (binutils), which stores "
                          "the plugin's manifest in the library")
    endif()
    set(manifest "${gen_dir}/${name}.manifest.json")
    set(check_flag "")
    if(P_SKIP_SCHEMA_CHECK)
      set(check_flag --no-schema-check)
    endif()
    add_custom_command(TARGET ${name} POST_BUILD
      COMMAND ${manifest_tool} ${check_flag} "$<TARGET_FILE:${name}>" "${manifest}" ${abs_schemas}
      COMMAND ${CMAKE_OBJCOPY} --remove-section=strata_manifest
              "--add-section=strata_manifest=${manifest}"
              "--set-section-flags=strata_manifest=contents,readonly" "$<TARGET_FILE:${name}>"
      COMMENT "Storing the manifest of plugin ${name}"
      VERBATIM)
  endif()
  if(NOT P_NO_INSTALL AND DEFINED STRATA_PLUGIN_SUBDIR)
    install(TARGETS ${name} LIBRARY DESTINATION ${STRATA_PLUGIN_SUBDIR})
    if(P_SCHEMAS)
      install(FILES ${P_SCHEMAS} DESTINATION ${CMAKE_INSTALL_DATADIR}/strata/schemas/stages)
    endif()
  endif()
endfunction()

# strata_add_plugin_test(<name> SOURCES <src>... [PLUGIN <plugin target>] [LIBRARIES <lib>...]
#                        [TIMEOUT <seconds>])
#
# A GoogleTest executable for a plugin's stages, linked with strata::testing (StageRunner,
# strata/testing.h) and GTest::gtest_main, its tests registered with CTest. A MODULE library
# cannot be linked, so the stages' code reaches the tests one of two ways. PLUGIN: the plugin's
# own sources are compiled into the test too (with its generated schema header and its
# LIBRARIES), which suits a small plugin:
#   strata_add_plugin(hello_plugin SOURCES hello.cpp SCHEMAS hello.pose_offset.json)
#   strata_add_plugin_test(hello_tests SOURCES hello_test.cpp PLUGIN hello_plugin)
# LIBRARIES: what the tests need besides, typically a static library of the stage sources
# that the plugin links as well, e.g.
#   add_library(acme_stages STATIC inflate.cpp)
#   strata_add_plugin(acme SOURCES plugin.cpp SCHEMAS schemas/acme.inflate.json
#                     LIBRARIES acme_stages)
#   strata_add_plugin_test(acme_tests SOURCES tests/inflate_test.cpp LIBRARIES acme_stages)
# TIMEOUT: CTest's limit for each test of the executable (default 300 s), so that a stage that
# hangs fails its test instead of holding the run.
function(strata_add_plugin_test name)
  cmake_parse_arguments(T "" "PLUGIN;TIMEOUT" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(NOT T_SOURCES)
    message(FATAL_ERROR "strata_add_plugin_test(${name}): SOURCES is required")
  endif()
  if(NOT TARGET GTest::gtest_main)
    find_package(GTest REQUIRED)
  endif()
  include(GoogleTest)
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE strata::testing GTest::gtest_main ${T_LIBRARIES})
  if(T_PLUGIN)
    get_target_property(plugin_sources ${T_PLUGIN} STRATA_PLUGIN_SOURCES)
    get_target_property(plugin_gen ${T_PLUGIN} STRATA_PLUGIN_GENERATED_DIR)
    get_target_property(plugin_libs ${T_PLUGIN} STRATA_PLUGIN_LIBRARIES)
    if(NOT plugin_sources)
      message(FATAL_ERROR "strata_add_plugin_test(${name}): ${T_PLUGIN} is not a strata_add_plugin() target")
    endif()
    target_sources(${name} PRIVATE ${plugin_sources})
    target_include_directories(${name} PRIVATE "${plugin_gen}")
    if(plugin_libs)
      target_link_libraries(${name} PRIVATE ${plugin_libs})
    endif()
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${T_TIMEOUT})
endfunction()

# strata_embed_schemas(<target> NAME <name> SCHEMAS <file.json>... [SKIP_SCHEMA_CHECK])
#
# The schema header of strata_add_plugin() for another target: typically the static library of
# a plugin family's stage classes, whose spec() sits beside each class and which the plugin and
# the stage tests both link. Generates "<name>_schemas.h" (the files checked first, as in
# strata_add_plugin) and puts its directory on <target>'s PUBLIC include path.
function(strata_embed_schemas target)
  cmake_parse_arguments(E "SKIP_SCHEMA_CHECK" "NAME" "SCHEMAS" ${ARGN})
  if(NOT E_NAME OR NOT E_SCHEMAS)
    message(FATAL_ERROR "strata_embed_schemas(${target}): NAME and SCHEMAS are required")
  endif()
  set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/${target}_schemas_generated")
  set(skip "")
  if(E_SKIP_SCHEMA_CHECK)
    set(skip SKIP_SCHEMA_CHECK)
  endif()
  _strata_schema_header(${target} "${gen_dir}/${E_NAME}_schemas.h" "${target}" ${skip}
                        SCHEMAS ${E_SCHEMAS})
  target_include_directories(${target} PUBLIC "${gen_dir}")
endfunction()
