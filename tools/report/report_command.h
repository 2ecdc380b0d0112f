// `strata report DIR [-o FILE]`: one self-contained HTML page for a run folder (metrics.json
// and the run's outputs) or a sweep folder (sweep.db and the runs' folders), that works offline.
//
//   strata report runs/sweep1            writes runs/sweep1/report.html
//   strata report runs/run1 -o run1.html
//
// The page (report.js draws it from the model of report_data.h): a header (sweep name or
// pipeline, run and failure counts, strata versions); a table of every run, sortable by any
// column; per sweep axis and headline metric a chart of the metric's marginal mean by variant
// with its min-max spread, one series per dataset (for a run folder, one bar chart of its
// metrics); the map PNGs of the pictured runs; a run's TUM trajectories over its map_server
// maps. Opened as report.html#selftest the page checks itself and writes a JSON verdict into
// <pre id="selftest"> (tests/report_test.py reads it through headless Chromium).
//
// Chart.js is inlined from $STRATA_CHARTJS when set, else from the file found at configure time
// (Debian package libjs-chart.js); neither there is a runtime failure (exit 1). The page is
// written atomically (temporary + rename). Exit 0 ok, 1 runtime failure, 2 bad input.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace strata::cli {

struct ReportArgs {
  std::string dir;     // a run folder or a sweep folder
  std::string output;  // the page; "" for DIR/report.html
};

// Declares the `report` subcommand on `app`, bound to `args`.
CLI::App* addReportCommand(CLI::App& app, ReportArgs& args);

// Writes the page and returns the exit code (InputError for a bad DIR propagates: exit 2).
int runReport(const ReportArgs& args);

}  // namespace strata::cli
