// strata-report: `strata report DIR` (report_command.h), its own executable beside `strata`, so
// that the runtime binary links neither SQLite nor the page's assets.
#include "report_command.h"
#include "tool_main.h"

int main(int argc, char** argv) {
  CLI::App app{"strata report: one self-contained HTML page for a run or sweep folder"};
  app.name("strata");
  strata::cli::ReportArgs args;
  strata::cli::addReportCommand(app, args);
  return strata::tools::toolMain(argc, argv, app, "report",
                                 [&] { return strata::cli::runReport(args); });
}
