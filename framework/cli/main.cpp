// strata: the command line (DESIGN.md, "Command line").
//
//   strata run PIPELINE [--set k=v]... [--out DIR] [--threads N] [--trace FILE] [--metrics FILE]
//   strata validate PIPELINE [--set k=v]...
//   strata plugins [describe TYPE]
//   strata graph PIPELINE [--set k=v]...
//   strata info FILE [--driver TYPE] [--set param=value]... [--json]
//   strata eval traj EST GT [--max-dt S] [--stamp-tolerance S] [--json]   (or eval A B)
//   strata sim SCENE OUT_DIR [--seed N] [--force]
//   strata calibrate CAPTURE [--init x,y,z,roll,pitch,yaw] [--out calibration.yaml] [--set S.P=V]
//
// Exit codes: 0 ok, 1 runtime failure, 2 bad input (file, flag, pipeline),
// 130 interrupted by SIGINT (every stage still finished; outputs marked partial). A second
// Ctrl-C during that shutdown abandons the stage calls under way (named on stderr), finishes
// nothing more and exits 130 at once; a third kills the process.
// Errors go to stderr with one clear line first; results go to stdout.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "executor.h"
#include "info.h"
#include "new_plugin.h"
#include "pipeline.h"
#include "plugin_registry.h"
#include "run.h"
#include "sweep_command.h"

namespace {

using strata::runtime::PipelineError;
using strata::runtime::PluginRegistry;

constexpr int kExitOk = 0;
constexpr int kExitRuntime = 1;
constexpr int kExitInput = 2;
constexpr int kExitInterrupted = 130;  // 128 + SIGINT

std::atomic<bool> g_stop{false};
std::atomic<bool> g_abandon{false};
// Whether something watches g_abandon (a pipeline run, a sweep): else a second Ctrl-C kills.
std::atomic<bool> g_abandon_watched{false};

extern "C" void onSigint(int) {
  if (!g_stop.exchange(true)) return;  // first: stop cleanly
  if (g_abandon_watched.load() && !g_abandon.exchange(true)) return;  // second: abandon
  // The user wants out now.
  std::signal(SIGINT, SIG_DFL);
  std::raise(SIGINT);
}

// After a run that left a thread inside a stage (RunResult::abandoned): names the calls left
// running and ends the process without unloading the libraries under that thread.
int endRun(const strata::runtime::RunResult& result, int code) {
  if (!result.abandoned) return code;
  for (const auto& call : result.abandoned_calls) {
    std::fprintf(stderr, "strata: left running: %s\n", call.c_str());
  }
  std::fflush(nullptr);
  std::_Exit(code);
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

void setupLogging(const std::string& level) {
  auto logger = spdlog::stderr_color_mt("strata");
  logger->set_pattern("%^%l%$ [%n] %v");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(level));
}

// Prints every diagnostic: the first is the headline.
int reportPipelineError(const PipelineError& e) {
  const auto& diags = e.diagnostics();
  if (diags.empty()) {
    std::fprintf(stderr, "strata: %s\n", e.what());
    return kExitInput;
  }
  for (const auto& d : diags) std::fprintf(stderr, "%s\n", d.str().c_str());
  if (diags.size() > 1) std::fprintf(stderr, "%zu errors\n", diags.size());
  return kExitInput;
}

PluginRegistry loadRegistry(bool warn_refused) {
  PluginRegistry registry;
  registry.loadDirectories(PluginRegistry::defaultSearchPath());
  if (warn_refused) {
    for (const auto& r : registry.refused()) {
      spdlog::warn("plugin {} refused: {}", r.file.string(), r.reason);
    }
  }
  return registry;
}

struct PipelineArgs {
  std::string file;
  std::vector<std::string> sets;
};

void addPipelineArgs(CLI::App* cmd, PipelineArgs& args) {
  cmd->add_option("PIPELINE", args.file, "pipeline YAML file")->required();
  cmd->add_option("--set", args.sets,
                  "override a param (stage.param=value), swap a stage type (stage.type=TYPE) or "
                  "rewire an input (stage.in.PORT=STAGE.PORT); repeatable")
      ->type_name("K=V")
      ->allow_extra_args(false);
}

strata::runtime::ResolvedPipeline loadAndResolve(const PipelineArgs& args,
                                                 const PluginRegistry& registry) {
  return strata::runtime::loadAndResolve(args.file, args.sets, registry);
}

std::string jsonType(const nlohmann::json& p) {
  if (!p.contains("type")) return p.contains("enum") ? "enum" : "any";
  const auto& t = p["type"];
  std::string out;
  if (t.is_array()) {
    for (const auto& x : t) out += (out.empty() ? "" : "|") + x.get<std::string>();
  } else {
    out = t.get<std::string>();
  }
  if (out == "array" && p.contains("items") && p["items"].contains("type") &&
      p["items"]["type"].is_string()) {
    out += "<" + p["items"]["type"].get<std::string>() + ">";
  }
  return out;
}

std::string constraints(const nlohmann::json& p) {
  std::string out;
  auto add = [&](const std::string& s) { out += (out.empty() ? "" : ", ") + s; };
  if (p.contains("minimum")) add(">= " + p["minimum"].dump());
  if (p.contains("exclusiveMinimum")) add("> " + p["exclusiveMinimum"].dump());
  if (p.contains("maximum")) add("<= " + p["maximum"].dump());
  if (p.contains("exclusiveMaximum")) add("< " + p["exclusiveMaximum"].dump());
  if (p.contains("enum")) {
    std::string e;
    for (const auto& v : p["enum"]) e += (e.empty() ? "" : "|") + v.dump();
    add("one of " + e);
  }
  if (p.contains("minItems")) add("min items " + p["minItems"].dump());
  if (p.contains("maxItems")) add("max items " + p["maxItems"].dump());
  return out;
}

void printPorts(const char* label, const std::vector<strata::PortSpec>& ports, bool inputs) {
  for (const auto& p : ports) {
    std::printf("    %-6s %-14s %-16s%s%s\n", label, p.name.c_str(), p.type.c_str(),
                inputs && !p.required ? " (optional)" : "",
                p.description.empty() ? "" : ("  " + p.description).c_str());
  }
}

int cmdPlugins(bool verbose_paths) {
  PluginRegistry registry = loadRegistry(false);
  std::printf("search path:\n");
  for (const auto& d : PluginRegistry::defaultSearchPath()) std::printf("  %s\n", d.c_str());
  std::printf("\n");
  // One block per library, in the order the libraries were found; its types sorted.
  std::vector<std::filesystem::path> files;
  for (const auto& name : registry.types()) {
    const auto& file = registry.find(name)->file;
    if (std::find(files.begin(), files.end(), file) == files.end()) files.push_back(file);
  }
  std::stable_sort(files.begin(), files.end(), [&](const auto& a, const auto& b) {
    const auto& order = registry.loaded();
    const auto ia = std::find(order.begin(), order.end(), a) - order.begin();
    const auto ib = std::find(order.begin(), order.end(), b) - order.begin();
    return (a.empty() ? -1 : ia) < (b.empty() ? -1 : ib);
  });
  for (const auto& file : files) {
    bool header = false;
    for (const auto& name : registry.types()) {
      const auto* t = registry.find(name);
      if (t->file != file) continue;
      if (!header) {
        std::printf("plugin %s %s  %s\n", t->plugin_name.c_str(), t->plugin_version.c_str(),
                    file.empty() ? "(built in)" : file.c_str());
        header = true;
      }
      std::printf("  %-28s %s\n", name.c_str(), t->spec.summary.c_str());
      printPorts("in", t->spec.inputs, true);
      printPorts("out", t->spec.outputs, false);
    }
  }
  if (registry.types().empty()) std::printf("no stage types found\n");
  for (const auto& r : registry.refused()) {
    std::printf("refused %s: %s\n", r.file.c_str(), r.reason.c_str());
  }
  return kExitOk;
}

int cmdDescribe(const std::string& type) {
  PluginRegistry registry = loadRegistry(true);
  const auto* t = registry.find(type);
  if (t == nullptr) {
    std::string hint;
    for (const auto& c : registry.closest(type)) hint += (hint.empty() ? "" : ", ") + c;
    std::fprintf(stderr, "strata: error: unknown stage type '%s'%s\n", type.c_str(),
                 hint.empty() ? "" : (" (did you mean " + hint + "?)").c_str());
    return kExitInput;
  }
  std::printf("%s  %s\n", t->spec.type.c_str(), t->spec.summary.c_str());
  std::printf("  plugin %s %s  %s\n", t->plugin_name.c_str(), t->plugin_version.c_str(),
              t->file.empty() ? "(built in)" : t->file.c_str());
  std::printf("inputs:\n");
  if (t->spec.inputs.empty()) std::printf("  (none: a source)\n");
  for (const auto& p : t->spec.inputs) {
    std::printf("  %-14s %-16s %s%s\n", p.name.c_str(), p.type.c_str(),
                p.required ? "required" : "optional",
                p.description.empty() ? "" : ("  " + p.description).c_str());
  }
  std::printf("outputs:\n");
  if (t->spec.outputs.empty()) std::printf("  (none)\n");
  for (const auto& p : t->spec.outputs) {
    std::printf("  %-14s %-16s %s\n", p.name.c_str(), p.type.c_str(), p.description.c_str());
  }
  std::printf("params:\n");
  const auto& schema = t->schema->json();
  if (!schema.contains("properties") || schema["properties"].empty()) {
    std::printf("  (none)\n");
    return kExitOk;
  }
  std::set<std::string> required;
  if (schema.contains("required")) {
    for (const auto& r : schema["required"]) required.insert(r.get<std::string>());
  }
  int name_w = 4;
  for (const auto& [key, p] : schema["properties"].items()) {
    name_w = std::max(name_w, static_cast<int>(key.size()));
  }
  std::printf("  %-*s %-16s %-18s %s\n", name_w, "name", "type", "default", "description");
  for (const auto& [key, p] : schema["properties"].items()) {
    std::string def = p.contains("default") ? p["default"].dump()
                                            : (required.count(key) ? "(required)" : "(none)");
    std::string desc = p.value("description", "");
    const std::string c = constraints(p);
    if (!c.empty()) desc += (desc.empty() ? "[" : " [") + c + "]";
    std::printf("  %-*s %-16s %-18s %s\n", name_w, key.c_str(), jsonType(p).c_str(), def.c_str(),
                desc.c_str());
  }
  return kExitOk;
}

int cmdValidate(const PipelineArgs& args) {
  PluginRegistry registry = loadRegistry(true);
  const auto resolved = loadAndResolve(args, registry);
  std::printf("%s: ok (%zu stages, %zu wires)\n", args.file.c_str(), resolved.doc.stages.size(),
              resolved.edges.size());
  return kExitOk;
}

int cmdGraph(const PipelineArgs& args) {
  PluginRegistry registry = loadRegistry(true);
  const auto resolved = loadAndResolve(args, registry);
  std::fputs(strata::runtime::toDot(resolved).c_str(), stdout);
  return kExitOk;
}

struct RunArgs {
  PipelineArgs pipeline;
  std::string out_dir;
  std::string trace_file;
  std::string metrics_file;
  int threads = 1;
  bool progress = false;
  bool no_progress = false;
  bool quiet = false;
  double finish_timeout = 600.0;
};

// Writes `text` to `path` through a temporary file in the same folder and a rename, so that a
// reader (a sweep collecting results) never sees half a file.
bool writeAtomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) return false;
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  return !ec;
}

int cmdRun(const RunArgs& args) {
  PluginRegistry registry = loadRegistry(true);
  strata::runtime::RunOptions options;
  options.threads = args.threads;
  options.out_dir = args.out_dir;
  options.trace_file = args.trace_file;
  options.progress = args.progress || (!args.no_progress && isatty(STDERR_FILENO));
  options.stop = &g_stop;
  options.abandon = &g_abandon;
  options.finish_timeout = args.finish_timeout;
  if (!args.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(args.out_dir, ec);
    if (ec) {
      std::fprintf(stderr, "strata: error: cannot create --out directory %s: %s\n",
                   args.out_dir.c_str(), ec.message().c_str());
      return kExitInput;
    }
  }
  g_abandon_watched = true;
  std::signal(SIGINT, onSigint);
  const auto run =
      strata::runtime::runPipelineFile(args.pipeline.file, args.pipeline.sets, options, registry);
  std::signal(SIGINT, SIG_DFL);
  const auto& result = run.result;
  if (!args.quiet) std::fputs(strata::runtime::formatSummary(result).c_str(), stderr);
  if (!args.metrics_file.empty()) {
    nlohmann::json m = strata::runtime::runMetrics(run);
    if (result.exit_code == 0 && g_stop.load()) m["exit_code"] = kExitInterrupted;
    if (!writeAtomically(args.metrics_file, m.dump(2) + "\n")) {
      std::fprintf(stderr, "strata: error: cannot write --metrics file %s\n",
                   args.metrics_file.c_str());
      return endRun(result, kExitRuntime);
    }
  }
  if (result.exit_code != 0) {
    std::fprintf(stderr, "strata: error: %s\n", result.error.c_str());
    return endRun(result, result.exit_code);
  }
  if (g_abandon.load()) {
    std::fprintf(stderr,
                 "strata: interrupted twice: the run was abandoned; not finished: %s; outputs "
                 "written before are partial\n",
                 joined(result.unfinished).c_str());
    return endRun(result, kExitInterrupted);
  }
  if (g_stop.load()) {
    // The shell's convention for a run ended by Ctrl-C, so that sweeps can tell
    // an interrupted run from a complete one.
    std::fprintf(stderr, "strata: interrupted: every stage finished, outputs are partial\n");
    return endRun(result, kExitInterrupted);
  }
  return endRun(result, kExitOk);
}

struct CalibrateArgs {
  std::string capture;
  std::string init;
  std::string out = "calibration.yaml";
  std::vector<std::string> sets;  // --set STAGE.PARAM=VALUE on the embedded pipeline
  bool progress = false;
};

// `strata calibrate CAPTURE`: the capture (a dataset folder, one stereo frame per board pose)
// played by driver.dataset into calib.triangle, as this pipeline. strict: a malformed scan line
// of a capture is an error (FILE:LINE), not a pose quietly left without its scan.
constexpr const char* kCalibratePipeline = R"(pipeline: calibrate
stages:
  - id: capture
    type: driver.dataset
    params: {path: capture, strict: true}
  - id: calibrate
    type: calib.triangle
    in: {scan: capture.scan, stereo: capture.stereo}
)";

int cmdCalibrate(const CalibrateArgs& args) {
  std::vector<std::string> sets = {"capture.path=" + args.capture};
  if (!args.init.empty()) {
    // --init x,y,z,roll,pitch,yaw: six numbers, or the error names the flag.
    std::vector<std::string> parts;
    std::string part;
    for (char c : args.init + ",") {
      if (c != ',') {
        part += c;
        continue;
      }
      parts.push_back(part);
      part.clear();
    }
    for (const auto& x : parts) {
      char* end = nullptr;
      std::strtod(x.c_str(), &end);
      if (x.empty() || end == x.c_str() || *end != '\0' || parts.size() != 6) {
        std::fprintf(stderr,
                     "strata: error: --init '%s': expected x,y,z,roll,pitch,yaw (six numbers: the "
                     "camera's position in the laser frame in metres, its orientation in "
                     "degrees)\n",
                     args.init.c_str());
        return kExitInput;
      }
    }
    sets.push_back("calibrate.init=[" + args.init + "]");
  }
  const std::filesystem::path out(args.out);
  const std::filesystem::path dir = out.has_parent_path() ? out.parent_path() : ".";
  sets.push_back("calibrate.path=" + out.string());
  sets.push_back("calibrate.report=" + (dir / "calibration_report.json").string());
  sets.push_back("calibrate.pictures=" + (dir / "calibration_poses").string());
  sets.insert(sets.end(), args.sets.begin(), args.sets.end());
  PluginRegistry registry = loadRegistry(true);
  auto doc = strata::runtime::loadPipelineText(kCalibratePipeline, "strata calibrate",
                                               strata::runtime::parseOverrides(sets));
  const auto resolved = strata::runtime::resolvePipeline(std::move(doc), registry);
  strata::runtime::loadStageLibraries(resolved);
  strata::runtime::RunOptions options;
  options.progress = args.progress;
  options.stop = &g_stop;
  options.abandon = &g_abandon;
  g_abandon_watched = true;
  std::signal(SIGINT, onSigint);
  const auto result = strata::runtime::runPipeline(resolved, options);
  std::signal(SIGINT, SIG_DFL);
  if (result.exit_code != 0) {
    std::fprintf(stderr, "strata: error: %s\n", result.error.c_str());
    return endRun(result, result.exit_code);
  }
  if (g_abandon.load()) {
    std::fprintf(stderr, "strata: interrupted twice: the calibration was abandoned; not "
                         "finished: %s\n",
                 joined(result.unfinished).c_str());
    return endRun(result, kExitInterrupted);
  }
  std::printf("%s\n", out.c_str());
  return kExitOk;
}

// Replaces this process with bin/strata-NAME beside this binary (else strata-NAME on PATH),
// passing NAME and its arguments. Returns only if neither can be run.
int runTool(const std::string& name, const std::vector<std::string>& rest) {
  const std::string program = "strata-" + name;
  std::vector<std::string> args{program, name};
  args.insert(args.end(), rest.begin(), rest.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);
  std::string beside;
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    beside = (self.parent_path() / program).string();
    ::execv(beside.c_str(), argv.data());
  }
  ::execvp(program.c_str(), argv.data());
  std::fprintf(stderr, "strata: error: `strata %s` runs %s, found neither at %s nor on PATH\n",
               name.c_str(), program.c_str(), beside.empty() ? "(unknown)" : beside.c_str());
  return kExitInput;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Strata: plugin-based perception pipelines for mobile robots"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("strata ") + STRATA_VERSION);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));

  RunArgs run_args;
  auto* run = app.add_subcommand("run", "run a pipeline");
  addPipelineArgs(run, run_args.pipeline);
  run->add_option("--out", run_args.out_dir, "directory under which relative output paths land");
  run->add_option("--threads", run_args.threads,
                  "worker threads; stages are pipelined, outputs are the same as with 1")
      ->check(CLI::Range(1, 256));
  run->add_option("--trace", run_args.trace_file, "write a Chrome trace-event JSON (Perfetto)");
  run->add_option("--metrics", run_args.metrics_file,
                  "write the run's metrics as one JSON: every stage's metrics, counters and busy "
                  "time, wall time, peak memory (a relative path is taken from the working "
                  "directory)");
  run->add_flag("--progress", run_args.progress, "show progress even when stderr is no terminal");
  run->add_flag("--no-progress", run_args.no_progress, "never show progress");
  run->add_flag("-q,--quiet", run_args.quiet, "no run summary");
  run->add_option("--finish-timeout", run_args.finish_timeout,
                  "seconds one stage's finish() may take before it is abandoned: it fails (exit "
                  "1) and the other stages still finish, outputs marked partial; 0: no limit")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();

  PipelineArgs validate_args;
  auto* validate = app.add_subcommand("validate", "check a pipeline without running it");
  addPipelineArgs(validate, validate_args);

  PipelineArgs graph_args;
  auto* graph = app.add_subcommand("graph", "print the pipeline wiring as Graphviz DOT");
  addPipelineArgs(graph, graph_args);

  auto* plugins = app.add_subcommand("plugins", "list stage types and their ports");
  std::string describe_type;
  auto* describe = plugins->add_subcommand("describe", "ports and params of one stage type");
  describe->add_option("TYPE", describe_type, "stage type, e.g. map.grid2d")->required();

  strata::cli::InfoArgs info_args;
  auto* info = app.add_subcommand("info", "summarise a log, bag or dataset folder, like rosbag info");
  info->add_option("FILE", info_args.file, "CARMEN log, ROS bag, dataset or stereo sequence folder")
      ->required();
  info->add_option("--driver", info_args.driver, "driver stage type (default: from the file)");
  info->add_option("--set", info_args.sets, "a driver param, e.g. --set scan_topic=/base_scan")
      ->type_name("K=V")
      ->allow_extra_args(false);
  info->add_flag("--json", info_args.json, "print the summary as JSON");

  // `strata sim` and `strata eval` are tools of their own (bin/strata-sim, bin/strata-eval), run
  // as git runs git-foo; declared here for --help, their arguments passed on untouched.
  strata::sweep::SweepArgs sweep_args;
  auto* sweep = app.add_subcommand(
      "sweep", "run a sweep file's points (axes of --set variants over datasets) into a results "
               "database, N at a time, or plan them for GNU parallel / Slurm (docs/sweeps.md)");
  sweep->add_option("SWEEP", sweep_args.file, "sweep YAML file");
  sweep->add_option("--out", sweep_args.out_dir, "the sweep folder: runs/, sweep.db, sweep.csv, "
                                                 "report.html");
  sweep->add_option("-j,--jobs", sweep_args.jobs, "points run at the same time")
      ->check(CLI::Range(1, 256));
  sweep->add_flag("--plan", sweep_args.plan,
                  "validate and render the data, then write one command per missing point to "
                  "OUT/plan.txt (GNU parallel) and OUT/plan.slurm (a Slurm job array); runs none");
  sweep->add_flag("--validate", sweep_args.validate,
                  "check the sweep file and every point (as strata validate); run nothing");
  sweep->add_option("--point", sweep_args.point, "run one planned point (a line of plan.txt)");
  sweep->add_option("--collect", sweep_args.collect,
                    "merge the results of planned points found under these folders into "
                    "--out's sweep.db (the first folder is --out when --out is not given)");
  sweep->add_flag("--retry-failed", sweep_args.retry_failed,
                  "also run again the points recorded as failed");
  bool no_report = false;
  sweep->add_flag("--no-report", no_report, "do not write OUT/report.html");

  std::vector<CLI::App*> tools;
  for (const auto& [name, what] :
       {std::pair<const char*, const char*>{"sim", "render a dataset folder from a scene file "
                                                   "(strata-sim)"},
        {"eval", "score a result against ground truth: traj, map, voxels (strata-eval)"},
        {"report", "one offline HTML page of a run folder or a sweep folder (strata-report)"}}) {
    auto* tool = app.add_subcommand(name, what);
    tool->prefix_command();
    tool->set_help_flag();
    tools.push_back(tool);
  }

  CalibrateArgs calibrate_args;
  auto* calibrate = app.add_subcommand(
      "calibrate", "laser-camera extrinsics from a capture of the triangular board (calib.triangle)");
  calibrate->add_option("CAPTURE", calibrate_args.capture,
                        "a dataset folder: scan.clf, stereo/ (one frame per board pose), "
                        "calibration.yaml (intrinsics; its extrinsics are the default guess)")
      ->required();
  calibrate->add_option("--init", calibrate_args.init,
                        "initial guess x,y,z,roll,pitch,yaw: the camera in the laser frame, "
                        "metres and degrees (default: the capture's calibration.yaml)");
  calibrate->add_option("--out", calibrate_args.out,
                        "calibration.yaml to write; calibration_report.json and "
                        "calibration_poses/ land beside it");
  calibrate->add_option("--set", calibrate_args.sets,
                        "STAGE.PARAM=VALUE: a param of the embedded pipeline's stages, "
                        "'calibrate' (calib.triangle) or 'capture' (driver.dataset), e.g. "
                        "calibrate.use_right_image=false (repeatable)");

  strata::cli::NewPluginArgs new_plugin_args;
  auto* new_plugin = app.add_subcommand(
      "new-plugin", "write an out-of-tree plugin project (stage, schema, test) for TYPE in DIR");
  new_plugin->add_option("TYPE", new_plugin_args.type, "stage type with your own prefix, e.g. acme.inflate")
      ->required();
  new_plugin->add_option("DIR", new_plugin_args.dir, "directory to create (absent or empty)")
      ->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitInput;
  }
  try {
    setupLogging(log_level);
    if (*run) return cmdRun(run_args);
    if (*validate) return cmdValidate(validate_args);
    if (*graph) return cmdGraph(graph_args);
    if (*describe) return cmdDescribe(describe_type);
    if (*info) {
      // The driver's own info lines repeat what info prints; keep its warnings.
      if (log_level == "info") spdlog::set_level(spdlog::level::warn);
      info_args.progress = isatty(STDERR_FILENO);
      info_args.stop = &g_stop;
      std::signal(SIGINT, onSigint);
      return strata::cli::runInfo(info_args, loadRegistry(true));
    }
    if (*sweep) {
      sweep_args.report = !no_report;
      sweep_args.tty = isatty(STDERR_FILENO);
      sweep_args.progress = true;
      sweep_args.stop = &g_stop;
      sweep_args.abandon = &g_abandon;
      g_abandon_watched = true;
      const int modes = !sweep_args.file.empty() + !sweep_args.point.empty() +
                        !sweep_args.collect.empty();
      if (modes != 1) {
        std::fprintf(stderr, "strata: error: sweep: give one of SWEEP, --point KEY or "
                             "--collect DIR...\n");
        return kExitInput;
      }
      if (sweep_args.validate && sweep_args.out_dir.empty()) sweep_args.out_dir = "out/sweep";
      if (sweep_args.out_dir.empty() && sweep_args.collect.empty()) {
        std::fprintf(stderr, "strata: error: sweep: --out DIR is required\n");
        return kExitInput;
      }
      std::signal(SIGINT, onSigint);
      return strata::sweep::runSweep(sweep_args, loadRegistry(sweep_args.collect.empty()));
    }
    if (*calibrate) {
      calibrate_args.progress = isatty(STDERR_FILENO);
      return cmdCalibrate(calibrate_args);
    }
    if (*plugins) return cmdPlugins(false);
    if (*new_plugin) return strata::cli::runNewPlugin(new_plugin_args);
    for (auto* tool : tools) {
      if (*tool) return runTool(tool->get_name(), tool->remaining());
    }
  } catch (const PipelineError& e) {
    return reportPipelineError(e);
  } catch (const strata::InputError& e) {
    std::fprintf(stderr, "strata: error: %s\n", e.what());
    return kExitInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata: error: %s\n", e.what());
    return kExitRuntime;
  }
  return kExitOk;
}
