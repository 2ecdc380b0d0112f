# strata-report: `strata report DIR` (report_command.h), one self-contained offline HTML page for
# a run folder or a sweep folder. Its own script and style sheet (report.js, report.css) are
# compiled in; Chart.js is Debian's libjs-chart.js, read when a page is written and inlined.
find_package(SQLite3 REQUIRED)  # sweep.db
find_package(ZLIB REQUIRED)     # a PNG of a map that has only its PGM

# A UMD build (it defines window.Chart from a plain <script>): chart.umd*.js for Chart.js 4,
# chart.min.js for the 3.x that Debian 12 ships. Not chart.js itself: in 4.x that is an ES module.
find_file(STRATA_CHARTJS_FILE NAMES chart.umd.min.js chart.umd.js chart.min.js Chart.min.js
          PATHS /usr/share/javascript/chart.js NO_DEFAULT_PATH
          DOC "The Chart.js file strata-report inlines by default (Debian package libjs-chart.js)")
if(STRATA_CHARTJS_FILE)
  set(chartjs_default "${STRATA_CHARTJS_FILE}")
else()
  message(WARNING "Chart.js not found in /usr/share/javascript/chart.js (Debian package "
                  "libjs-chart.js): strata-report will need STRATA_CHARTJS=FILE to write a page")
  set(chartjs_default "")
endif()

set(assets_header ${CMAKE_CURRENT_BINARY_DIR}/generated/report_assets.h)
add_custom_command(
  OUTPUT ${assets_header}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${assets_header}
          -DJS=${CMAKE_CURRENT_SOURCE_DIR}/report.js -DCSS=${CMAKE_CURRENT_SOURCE_DIR}/report.css
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report.js ${CMAKE_CURRENT_SOURCE_DIR}/report.css
          ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  VERBATIM)

add_executable(strata_report_tool report_main.cpp report_command.cpp report_data.cpp
                                  report_page.cpp png_image.cpp ${assets_header})
set_target_properties(strata_report_tool PROPERTIES OUTPUT_NAME strata-report)
target_include_directories(strata_report_tool PRIVATE ${PROJECT_SOURCE_DIR}/tools/common
                                                      ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(strata_report_tool PRIVATE strata::formats SQLite::SQLite3 ZLIB::ZLIB
                                                 CLI11::CLI11 nlohmann_json::nlohmann_json
                                                 spdlog::spdlog)
target_compile_definitions(strata_report_tool PRIVATE STRATA_CHARTJS_DEFAULT="${chartjs_default}")

if(STRATA_BUILD_TESTS)
  # tests/report_test.py: Python, stdlib only. It builds a fake sweep folder and a fake run
  # folder and runs the tool on them; the browser test loads both pages in headless Chromium
  # (Debian package chromium): skipped (77) without it, failed without it when CI is set.
  set(report_test ${CMAKE_CURRENT_SOURCE_DIR}/tests/report_test.py)
  add_test(NAME report_cli_test
           COMMAND python3 ${report_test} --tool $<TARGET_FILE:strata_report_tool>
                   --out ${CMAKE_CURRENT_BINARY_DIR}/report_test_out/cli CliTest)
  add_test(NAME report_browser_test
           COMMAND python3 ${report_test} --tool $<TARGET_FILE:strata_report_tool>
                   --out ${CMAKE_CURRENT_BINARY_DIR}/report_test_out/browser BrowserTest)
  set_tests_properties(report_cli_test report_browser_test PROPERTIES TIMEOUT 120)
  set_tests_properties(report_browser_test PROPERTIES SKIP_RETURN_CODE 77)
endif()
