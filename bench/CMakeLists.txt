# Benchmarks (Google Benchmark). Run: build/bin/<name>. Never part of ctest.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src IN LISTS bench_sources)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE strata_runtime benchmark::benchmark)
endforeach()
# rosbag_bench reads the Intel bag through strata::formats_rosbag's reader and the drivers
# family's decoders (data outside the repo, see ../shared/data/README.md); without the plugins
# it is left out of the default build.
if(TARGET rosbag_bench)
  if(TARGET strata_drivers_core)
    target_link_libraries(rosbag_bench PRIVATE strata_drivers_core)
    target_compile_definitions(rosbag_bench PRIVATE
      STRATA_INTEL_BAG="${PROJECT_SOURCE_DIR}/../shared/data/intel/intel.bag")
  else()
    set_target_properties(rosbag_bench PROPERTIES EXCLUDE_FROM_ALL ON)
  endif()
endif()
# stereo_bench times the stereo family's matchers and filters on a frame of the simulated paper
# room (out/paper_room, from `strata sim`, read with the drivers' reader) or, without it, on a
# synthetic textured pair; without the stereo plugin it is left out of the default build.
if(TARGET stereo_bench)
  if(TARGET strata_stereo_core AND TARGET strata_mapping_core)
    target_link_libraries(stereo_bench PRIVATE strata_stereo_core strata_mapping_core)
    target_include_directories(stereo_bench PRIVATE ${PROJECT_SOURCE_DIR}/plugins/stereo/tests)
    if(TARGET strata_drivers_core)
      target_link_libraries(stereo_bench PRIVATE strata_drivers_core)
      target_compile_definitions(stereo_bench PRIVATE STRATA_HAVE_DRIVERS=1
        STRATA_PAPER_ROOM="${PROJECT_SOURCE_DIR}/out/paper_room")
    endif()
  else()
    set_target_properties(stereo_bench PROPERTIES EXCLUDE_FROM_ALL ON)
  endif()
endif()
# slam_bench times the slam family's matchers and the mapping family's grid update on the real logs (read with the drivers' readers
# and the slam tests' helpers); without the plugins it is left out of the default build.
if(TARGET slam_bench)
  if(TARGET strata_slam_core AND TARGET strata_drivers_core AND TARGET strata_mapping_core)
    # The slam tests' helpers run the stages under strata::testing::StageRunner.
    target_link_libraries(slam_bench PRIVATE strata_slam_core strata_drivers_core
                          strata_mapping_core strata::testing)
    target_include_directories(slam_bench PRIVATE ${PROJECT_SOURCE_DIR}/plugins/slam/tests)
    target_compile_definitions(slam_bench PRIVATE
      STRATA_MIT_CSAIL_CLF="${PROJECT_SOURCE_DIR}/../shared/data/mit-csail/mit-csail.clf"
      STRATA_INTEL_BAG="${PROJECT_SOURCE_DIR}/../shared/data/intel/intel.bag")
  else()
    set_target_properties(slam_bench PROPERTIES EXCLUDE_FROM_ALL ON)
  endif()
endif()
# octomap_bench: map.octomap3d's octree store against raw OctoMap on the same recorded clouds.
if(TARGET octomap_bench)
  if(TARGET strata_mapping_core)
    target_link_libraries(octomap_bench PRIVATE strata_mapping_core)
  else()
    set_target_properties(octomap_bench PROPERTIES EXCLUDE_FROM_ALL ON)
  endif()
endif()
