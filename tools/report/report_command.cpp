// strata report: reads the folder (report_data.h), finds Chart.js, writes the page
// (report_page.h).
#include "report_command.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "report_data.h"
#include "report_page.h"
#include "strata/error.h"
#include "strata/formats/atomic_file.h"

namespace strata::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kChartJsDefault = STRATA_CHARTJS_DEFAULT;

// Chart.js's text: $STRATA_CHARTJS, else the configure-time default.
std::string loadChartJs() {
  const char* env = std::getenv("STRATA_CHARTJS");
  const bool from_env = env != nullptr && *env != '\0';
  const std::string path = from_env ? env : kChartJsDefault;
  std::error_code ec;
  if (path.empty() || !fs::is_regular_file(path, ec)) {
    const std::string where =
        from_env ? "STRATA_CHARTJS='" + path + "' is no file"
                 : (path.empty() ? std::string("none was found when strata was configured")
                                 : "'" + path + "' is missing");
    throw RuntimeError("the report needs Chart.js: " + where +
                       " (install the Debian package libjs-chart.js, or set STRATA_CHARTJS to a "
                       "chart.umd.min.js or chart.min.js)");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in || text.str().empty()) throw RuntimeError("cannot read Chart.js from '" + path + "'");
  return text.str();
}

}  // namespace

CLI::App* addReportCommand(CLI::App& app, ReportArgs& args) {
  auto* report = app.add_subcommand(
      "report",
      "write one self-contained HTML page (tables, charts, maps) for a run or sweep folder");
  report->add_option("DIR", args.dir, "a run folder (metrics.json) or a sweep folder (sweep.db)")
      ->required();
  report->add_option("-o,--output", args.output, "the page to write (default DIR/report.html)")
      ->type_name("FILE");
  return report;
}

int runReport(const ReportArgs& args) {
  const fs::path dir = args.dir;
  // Input first: a bad folder is exit 2 even where Chart.js is missing.
  const nlohmann::json model = report::loadReport(dir);
  const std::string page = report::renderPage(model, loadChartJs());
  const fs::path output = args.output.empty() ? dir / "report.html" : fs::path(args.output);
  formats::writeFileAtomically(output, page);

  std::size_t failed = 0;
  for (const auto& run : model["runs"]) {
    if (!run["exit_code"].is_number() || run["exit_code"] != 0) ++failed;
  }
  std::printf("strata report: wrote %s (%zu run%s, %zu failed, %.1f MiB)\n",
              output.string().c_str(), model["runs"].size(), model["runs"].size() == 1 ? "" : "s",
              failed, static_cast<double>(page.size()) / (1 << 20));
  return 0;
}

}  // namespace strata::cli
