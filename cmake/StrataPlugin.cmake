# strata_add_plugin(<name> SOURCES <src>... [SCHEMAS <file.json>...] [LIBRARIES <lib>...]
#                   [OUTPUT_DIRECTORY <dir>] [NO_INSTALL])
#
# Builds a Strata plugin: a shared library loaded at run time by `strata`.
# Each JSON Schema file in SCHEMAS is embedded into the library; a source file
# of the plugin includes "<name>_schemas.h" and reads the file `stereo.bm.json`
# as `strata_schemas::stereo_bm` (non-alphanumerics become underscores).
#
# In the Strata build the library lands in the build's plugin directory and is
# installed to the install's; out of tree (find_package(strata CONFIG)) it lands
# in ${CMAKE_CURRENT_BINARY_DIR}/plugins unless OUTPUT_DIRECTORY says otherwise:
# point STRATA_PLUGIN_PATH there, or install it into STRATA_PLUGIN_INSTALL_DIR.

set(_STRATA_PLUGIN_MODULE_DIR "${CMAKE_CURRENT_LIST_DIR}")

function(strata_add_plugin name)
  cmake_parse_arguments(P "NO_INSTALL" "OUTPUT_DIRECTORY" "SOURCES;SCHEMAS;LIBRARIES" ${ARGN})
  if(NOT P_SOURCES)
    message(FATAL_ERROR "strata_add_plugin(${name}): SOURCES is required")
  endif()
  add_library(${name} MODULE ${P_SOURCES})
  set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/${name}_generated")
  set(header "${gen_dir}/${name}_schemas.h")
  set(abs_schemas "")
  foreach(s IN LISTS P_SCHEMAS)
    get_filename_component(a "${s}" ABSOLUTE)
    list(APPEND abs_schemas "${a}")
  endforeach()
  add_custom_command(
    OUTPUT "${header}"
    COMMAND ${CMAKE_COMMAND} "-DOUTPUT=${header}" "-DINPUTS=${abs_schemas}"
            -P "${_STRATA_PLUGIN_MODULE_DIR}/StrataEmbedSchemas.cmake"
    DEPENDS ${abs_schemas} "${_STRATA_PLUGIN_MODULE_DIR}/StrataEmbedSchemas.cmake"
    COMMENT "Embedding schemas of plugin ${name}"
    VERBATIM)
  target_sources(${name} PRIVATE "${header}")
  target_include_directories(${name} PRIVATE "${gen_dir}")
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
  if(NOT P_NO_INSTALL AND DEFINED STRATA_PLUGIN_SUBDIR)
    install(TARGETS ${name} LIBRARY DESTINATION ${STRATA_PLUGIN_SUBDIR})
    if(P_SCHEMAS)
      install(FILES ${P_SCHEMAS} DESTINATION ${CMAKE_INSTALL_DATADIR}/strata/schemas/stages)
    endif()
  endif()
endfunction()
