# Libraries the loader must refuse, each for one reason, plus one good plugin that sorts after
# them (to show a refusal does not stop the rest of the directory). Never installed.

# Built for plugin ABI 99. Its static constructor aborts, so a test that survives loading the
# directory proves none of its code ran (and no manifest can be asked of it at build time).
strata_add_plugin(wrong_abi_plugin SOURCES wrong_abi.cpp
  OUTPUT_DIRECTORY ${STRATA_BROKEN_PLUGIN_DIR} NO_INSTALL NO_MANIFEST)
target_compile_definitions(wrong_abi_plugin PRIVATE STRATA_PLUGIN_ABI_VERSION=99)

# A shared library with an exported function but no descriptor (also aborts if run).
add_library(no_descriptor_plugin MODULE no_descriptor.cpp)
set_target_properties(no_descriptor_plugin PROPERTIES PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${STRATA_BROKEN_PLUGIN_DIR})

# A text file named like a library.
add_custom_command(OUTPUT ${STRATA_BROKEN_PLUGIN_DIR}/not_a_library.so
  COMMAND ${CMAKE_COMMAND} -E make_directory ${STRATA_BROKEN_PLUGIN_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/not_a_library.txt
          ${STRATA_BROKEN_PLUGIN_DIR}/not_a_library.so
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/not_a_library.txt
  VERBATIM)
add_custom_target(not_a_library DEPENDS ${STRATA_BROKEN_PLUGIN_DIR}/not_a_library.so)

# A valid plugin (type broken_dir.ok) named to load after every refused file.
strata_add_plugin(zz_ok_plugin SOURCES ok.cpp
  OUTPUT_DIRECTORY ${STRATA_BROKEN_PLUGIN_DIR} NO_INSTALL)

add_dependencies(test_plugins wrong_abi_plugin no_descriptor_plugin not_a_library zz_ok_plugin)

# Stripped copies (as distribution packages ship them: no .symtab), in a subdirectory so that
# loading the directory above does not see them: the loader must still find the descriptor
# of a good plugin and still refuse a library without one.
if(CMAKE_STRIP)
  set(stripped_dir ${STRATA_BROKEN_PLUGIN_DIR}/stripped)
  add_custom_command(OUTPUT ${stripped_dir}/zz_ok_plugin.so ${stripped_dir}/no_descriptor_plugin.so
    COMMAND ${CMAKE_COMMAND} -E make_directory ${stripped_dir}
    COMMAND ${CMAKE_STRIP} $<TARGET_FILE:zz_ok_plugin> -o ${stripped_dir}/zz_ok_plugin.so
    COMMAND ${CMAKE_STRIP} $<TARGET_FILE:no_descriptor_plugin>
            -o ${stripped_dir}/no_descriptor_plugin.so
    DEPENDS zz_ok_plugin no_descriptor_plugin
    VERBATIM)
  add_custom_target(stripped_plugins
    DEPENDS ${stripped_dir}/zz_ok_plugin.so ${stripped_dir}/no_descriptor_plugin.so)
  add_dependencies(test_plugins stripped_plugins)
endif()
