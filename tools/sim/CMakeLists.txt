# strata_sim: the simulator behind `strata sim` (scene files -> dataset folders).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
find_package(octomap REQUIRED)  # ground_truth.bt

strata_embed_schema(scene_schema_header scene)

add_library(strata_sim STATIC scene.cpp path.cpp laser.cpp render.cpp writer.cpp capture.cpp
                              ${scene_schema_header})
target_include_directories(strata_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                      PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(strata_sim PUBLIC strata::sdk strata_config opencv_core opencv_imgcodecs
                                        Threads::Threads PRIVATE strata::formats)
target_include_directories(strata_sim SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# OctoMap writes ground_truth.bt; public because the tests read it back with it.
target_include_directories(strata_sim SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(strata_sim PUBLIC ${OCTOMAP_LIBRARIES})

add_executable(strata_sim_tool sim_main.cpp sim_command.cpp)
set_target_properties(strata_sim_tool PROPERTIES OUTPUT_NAME strata-sim)
target_include_directories(strata_sim_tool PRIVATE ${PROJECT_SOURCE_DIR}/tools/common)
target_link_libraries(strata_sim_tool PRIVATE strata_sim CLI11::CLI11 spdlog::spdlog)

if(STRATA_BUILD_TESTS)
  find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc calib3d)
  add_executable(sim_tests tests/sim_test.cpp tests/capture_test.cpp)
  target_include_directories(sim_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  # The CARMEN reader (strata::formats) reads the simulated log back.
  target_link_libraries(sim_tests PRIVATE strata_sim strata::formats opencv_calib3d opencv_imgproc
                                          GTest::gtest_main)
  if(TARGET strata_drivers_core)
    # driver.dataset (under strata::testing::StageRunner) reads the simulated dataset back.
    target_link_libraries(sim_tests PRIVATE strata_drivers_core strata::testing)
    target_compile_definitions(sim_tests PRIVATE STRATA_HAVE_DRIVERS=1)
  endif()
  target_compile_definitions(sim_tests PRIVATE
    STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STRATA_BINARY="$<TARGET_FILE:strata>")
  add_dependencies(sim_tests strata)  # SimCommand runs the binary
  gtest_discover_tests(sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# libFuzzer harness (cmake/StrataFuzz.cmake; inputs in fuzz/scene/).
strata_add_fuzzer(scene SOURCES fuzz/scene_fuzz.cpp LIBRARIES strata_sim)
