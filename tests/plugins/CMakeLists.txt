# Test-only plugin "test" (stage types test.*). It lands in STRATA_TEST_PLUGIN_DIR, outside the
# default search path, and is never installed: tests name the directory explicitly.
strata_add_plugin(strata_test_plugins
  SOURCES test_stages.cpp
  SCHEMAS schemas/test.source.json schemas/test.scale.json schemas/test.merge.json
          schemas/test.sink.json schemas/test.pose_source.json
          schemas/test.throwing_configure.json
          schemas/test.window.json schemas/test.lines.json
  OUTPUT_DIRECTORY ${STRATA_TEST_PLUGIN_DIR}
  NO_INSTALL)

# Everything the tests load: this plugin and the broken libraries (see ../plugins_broken).
add_custom_target(test_plugins DEPENDS strata_test_plugins)
