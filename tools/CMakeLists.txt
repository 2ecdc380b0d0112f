# Command-line tools that `strata` runs as subcommands (as git runs git-foo): `strata sim` is
# bin/strata-sim, `strata eval` bin/strata-eval, each beside the `strata` binary, so that the
# runtime binary links neither OpenCV nor the simulator (scripts/check_deps checks it).
add_subdirectory(sim)
add_subdirectory(eval)
add_subdirectory(report)
# Built with `strata`, so that every test and command that runs `strata sim`, `strata eval` or
# `strata report` has them.
add_dependencies(strata strata_sim_tool strata_eval_tool strata_report_tool)
install(TARGETS strata_sim_tool strata_eval_tool strata_report_tool
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(STRATA_BUILD_TESTS)
  # tools/plot_constraints.py (pose-graph constraints over a map, as a PNG): Python, stdlib only.
  add_test(NAME plot_constraints_test
           COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/plot_constraints_test.py)
endif()
