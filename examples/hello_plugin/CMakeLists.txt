# An out-of-tree Strata plugin: builds against an installed Strata with one CMake call.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<strata prefix> && cmake --build build
cmake_minimum_required(VERSION 3.16)
project(hello_plugin LANGUAGES CXX)

find_package(strata CONFIG REQUIRED)

# Lands in build/plugins/hello_plugin.so; `cmake --install` puts it in STRATA_PLUGIN_INSTALL_DIR
# only if you ask for it below.
strata_add_plugin(hello_plugin SOURCES hello.cpp SCHEMAS hello.pose_offset.json)
install(TARGETS hello_plugin LIBRARY DESTINATION ${STRATA_PLUGIN_INSTALL_DIR})

# Its unit test: the stage under strata::testing::StageRunner (`ctest` runs it).
enable_testing()
strata_add_plugin_test(hello_tests SOURCES hello_test.cpp PLUGIN hello_plugin)
