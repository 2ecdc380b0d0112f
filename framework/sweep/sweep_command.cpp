#include "sweep_command.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "run.h"
#include "strata/error.h"
#include "sweep_db.h"
#include "sweep_file.h"

extern char** environ;

namespace strata::sweep {

namespace fs = std::filesystem;
using nlohmann::json;
using runtime::Diagnostic;
using runtime::PipelineError;

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// FNV-1a, 64 bits: a stable hash of text (std::hash is not stable across builds).
std::string hashText(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    f.flush();
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

std::string isoNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string duration(double s) {
  char buf[32];
  if (s < 90) {
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  } else if (s < 5400) {
    std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  }
  return buf;
}

// What the data of a run is, for its key: a scene by its text, seed and sim overrides; a log
// or folder by its path, size and modification time (a folder: its top-level entries').
std::string dataIdentity(const Dataset& d, std::optional<int> seed) {
  std::string out;
  if (!d.scene.empty()) {
    out = "scene\n" + readFile(d.scene) + "\nseed " + std::to_string(seed.value_or(0));
    for (const auto& s : d.sim_set) out += "\n" + s;
    return out;
  }
  std::error_code ec;
  auto stamp = [&](const fs::path& p) {
    const auto size = fs::is_regular_file(p, ec) ? fs::file_size(p, ec) : 0;
    const auto time = fs::last_write_time(p, ec).time_since_epoch().count();
    return p.filename().string() + " " + std::to_string(size) + " " + std::to_string(time);
  };
  out = "path " + fs::absolute(d.path, ec).lexically_normal().string() + "\n" + stamp(d.path);
  if (fs::is_directory(d.path, ec)) {
    std::set<std::string> entries;
    for (const auto& e : fs::directory_iterator(d.path, ec)) entries.insert(stamp(e.path()));
    for (const auto& e : entries) out += "\n" + e;
  }
  return out;
}

// One run: a point on one dataset (at one seed).
struct Instance {
  std::string key;
  std::string point;
  json variants = json::object();
  std::size_t dataset = 0;
  std::optional<int> seed;
  std::string data;                // the dataset's path ({data})
  std::vector<runtime::Override> overrides;
  std::string run_dir;             // relative to the sweep folder
};

std::string instanceDataset(const Dataset& d, std::optional<int> seed) {
  return seed ? d.name + "-seed" + std::to_string(*seed) : d.name;
}

std::string overrideText(const runtime::Override& o) { return o.key + "=" + o.value; }

// The plan: everything a point's process needs, so that it need not re-read the sweep file.
json planJson(const SweepFile& s, const std::vector<Instance>& instances) {
  json axes = json::array();
  for (const auto& a : s.axes) {
    json vs = json::array();
    for (const auto& v : a.variants) vs.push_back(v.name);
    axes.push_back({{"name", a.name}, {"variants", vs}});
  }
  json datasets = json::array();
  for (const auto& d : s.datasets) datasets.push_back(d.name);
  json points = json::array();
  for (const auto& in : instances) {
    json ov = json::array();
    for (const auto& o : in.overrides) ov.push_back(overrideText(o));
    points.push_back({{"key", in.key},
                      {"point", in.point},
                      {"variants", in.variants},
                      {"dataset", s.datasets[in.dataset].name},
                      {"seed", in.seed ? json(*in.seed) : json(nullptr)},
                      {"overrides", ov},
                      {"run_dir", in.run_dir}});
  }
  return {{"sweep",
           {{"name", s.name}, {"file", s.file}, {"base", s.pipeline}, {"axes", axes},
            {"datasets", datasets}}},
          {"pipeline", s.pipeline},
          {"points", points}};
}

// This binary, for the processes a sweep starts (`strata sim`, `strata sweep --point`).
std::string selfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the strata binary (/proc/self/exe)");
  return p.string();
}

// Starts `args` with stdout and stderr to `log`; returns the pid. own_group: in a process group
// of its own, so that a Ctrl-C at the terminal reaches it once, forwarded by the sweep (a
// second SIGINT means "abandon").
pid_t spawn(const std::vector<std::string>& args, const fs::path& log, bool own_group = false) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  if (own_group) {
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
  }
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  return pid;
}

// The last line of a log that says "error", for a point whose process left no row.
std::string lastError(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last, any;
  while (std::getline(in, line)) {
    if (line.find("error") != std::string::npos) last = line;
    if (!line.empty()) any = line;
  }
  return last.empty() ? any : last;
}

struct Loaded {
  SweepFile sweep;
  std::vector<Instance> instances;
};

// Reads the sweep file, expands its points over the datasets and resolves every one of them
// (every load-time check of `strata validate`), so that bad input is refused before anything
// runs. Throws PipelineError with every problem, at its place in the sweep file.
Loaded load(const SweepArgs& args, const runtime::PluginRegistry& registry) {
  Loaded l;
  l.sweep = loadSweepFile(args.file);
  const SweepFile& s = l.sweep;
  std::vector<Diagnostic> diags;
  try {
    runtime::resolvePipeline(runtime::loadPipelineFile(s.pipeline), registry);
  } catch (const PipelineError& e) {
    for (const auto& d : e.diagnostics()) {
      // An unreadable file has no place of its own: the sweep's `pipeline:` line is it.
      diags.push_back(d.where.file.empty()
                          ? Diagnostic{s.pipeline_where, "pipeline: " + d.message}
                          : d);
    }
    throw PipelineError(diags);
  }
  std::set<std::string> seen;
  std::map<std::string, std::string> identity;  // per dataset instance
  for (const auto& point : s.points) {
    json variants = json::object();
    for (std::size_t a = 0; a < s.axes.size(); ++a) {
      variants[s.axes[a].name] = s.axes[a].variants[static_cast<std::size_t>(point[a])].name;
    }
    const std::string name = pointName(s, point);
    for (std::size_t di = 0; di < s.datasets.size(); ++di) {
      const Dataset& d = s.datasets[di];
      std::vector<std::optional<int>> seeds;
      if (d.scene.empty()) {
        seeds.push_back(std::nullopt);
      } else {
        for (int seed : d.seeds) seeds.emplace_back(seed);
      }
      for (const auto& seed : seeds) {
        Instance in;
        in.point = name;
        in.variants = variants;
        in.dataset = di;
        in.seed = seed;
        const std::string ds_name = instanceDataset(d, seed);
        in.data = d.scene.empty() ? d.path
                                  : (fs::path(args.out_dir) / "data" / ds_name).string();
        in.overrides = substituteData(d.set, in.data);
        for (std::size_t a = 0; a < s.axes.size(); ++a) {
          for (const auto& o : s.axes[a].variants[static_cast<std::size_t>(point[a])].set) {
            in.overrides.push_back(o);
          }
        }
        in.run_dir = (fs::path("runs") / ds_name / name).string();
        try {
          const auto resolved = runtime::resolvePipeline(
              runtime::loadPipelineFile(s.pipeline, in.overrides), registry);
          if (!identity.count(ds_name)) identity[ds_name] = dataIdentity(d, seed);
          std::string plugins;
          for (const auto* t : resolved.types) {
            if (t != nullptr) plugins += t->plugin_name + " " + t->plugin_version + "\n";
          }
          // The data's own path is left out of the key (it is in the identity): the same
          // sweep into another folder, or planned on another machine, has the same keys.
          std::string canonical = runtime::canonicalPipeline(resolved).dump();
          for (std::size_t at = canonical.find(in.data); !in.data.empty() && at != std::string::npos;
               at = canonical.find(in.data, at + 6)) {
            canonical.replace(at, in.data.size(), "{data}");
          }
          in.key = hashText(canonical + "\n" + identity[ds_name] + "\nstrata " + STRATA_VERSION +
                            "\n" + plugins);
        } catch (const PipelineError& e) {
          // The same mistake shows in many points: report it once, with the first point.
          for (const auto& dg : e.diagnostics()) {
            if (!seen.insert(dg.str()).second) continue;
            diags.push_back({dg.where, dg.message + " (point " + name + ", dataset " + ds_name + ")"});
          }
          continue;
        }
        l.instances.push_back(std::move(in));
      }
    }
  }
  if (!diags.empty()) throw PipelineError(diags);
  return l;
}

// Renders every scene dataset at every seed that is not rendered already (a marker with the
// scene's identity, written after `strata sim` succeeded).
void renderScenes(const Loaded& l, const SweepArgs& args) {
  for (const Dataset& d : l.sweep.datasets) {
    if (d.scene.empty()) continue;
    for (int seed : d.seeds) {
      const std::string name = instanceDataset(d, seed);
      const fs::path dir = fs::path(args.out_dir) / "data" / name;
      const fs::path marker = fs::path(args.out_dir) / "data" / (name + ".rendered");
      const std::string identity = hashText(dataIdentity(d, seed));
      std::error_code ec;
      if (fs::exists(marker, ec) && readFile(marker) == identity + "\n" && fs::exists(dir, ec)) {
        continue;
      }
      fs::create_directories(dir.parent_path());
      std::fprintf(stderr, "sweep %s: rendering %s at seed %d into %s\n", l.sweep.name.c_str(),
                   d.scene.c_str(), seed, dir.c_str());
      std::vector<std::string> cmd = {selfExe(), "sim", d.scene, dir.string(), "--seed",
                                      std::to_string(seed), "--force"};
      for (const auto& s : d.sim_set) {
        cmd.push_back("--set");
        cmd.push_back(s);
      }
      const fs::path log = fs::path(args.out_dir) / "data" / (name + ".log");
      const pid_t pid = spawn(cmd, log);
      int status = 0;
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      if (args.stop != nullptr && args.stop->load()) throw std::runtime_error("interrupted");
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        throw std::runtime_error("strata sim " + d.scene + " --seed " + std::to_string(seed) +
                                 " failed: " + lastError(log) + " (log: " + log.string() + ")");
      }
      writeAtomically(marker, identity + "\n");
    }
  }
}

// Runs one planned point in this process (the library call) and writes its row.
int runPoint(const SweepArgs& args, const runtime::PluginRegistry& registry) {
  const auto start = Clock::now();
  const fs::path dir(args.out_dir);
  const fs::path plan_file = dir / "plan.json";
  if (!fs::exists(plan_file)) {
    throw InputError("no " + plan_file.string() + ": run `strata sweep SWEEP.yaml --out " +
                     args.out_dir + " --plan` first");
  }
  const json plan = json::parse(readFile(plan_file));
  const json* point = nullptr;
  for (const auto& p : plan["points"]) {
    if (p["key"] == args.point) point = &p;
  }
  if (point == nullptr) throw InputError("no point " + args.point + " in " + plan_file.string());
  RunRow row;
  row.key = args.point;
  row.sweep = plan["sweep"]["name"].get<std::string>();
  row.point = (*point)["point"].get<std::string>();
  row.variants = (*point)["variants"];
  row.dataset = (*point)["dataset"].get<std::string>();
  if (!(*point)["seed"].is_null()) row.seed = (*point)["seed"].get<int>();
  row.overrides = (*point)["overrides"].get<std::vector<std::string>>();
  row.run_dir = (*point)["run_dir"].get<std::string>();
  row.strata_version = STRATA_VERSION;
  const fs::path run_dir = dir / row.run_dir;
  fs::create_directories(run_dir);
  runtime::RunOptions options;
  options.out_dir = run_dir;
  options.stop = args.stop;
  options.abandon = args.abandon;
  options.finish_timeout = args.finish_timeout;
  const auto run_start = Clock::now();
  bool abandoned = false;  // a thread left inside a stage: end with _Exit
  try {
    const runtime::PipelineRun run = runtime::runPipelineFile(
        plan["pipeline"].get<std::string>(), row.overrides, options, registry);
    // What `strata run` of the same point costs: loading, resolving, the plugins' code, the run.
    row.run_seconds = secondsSince(run_start);
    abandoned = run.result.abandoned;
    json m = runtime::runMetrics(run);
    const bool interrupted = run.result.exit_code == 0 && args.stop != nullptr && args.stop->load();
    if (interrupted) m["exit_code"] = 130;
    writeAtomically(run_dir / "metrics.json", m.dump(2) + "\n");
    row.exit_code = m["exit_code"].get<int>();
    row.error = run.result.error;
    row.plugins = m["plugins"];
    row.metrics = m["metrics"];
    row.counters = m["counters"];
    row.busy = m["busy_seconds"];
  } catch (const PipelineError& e) {
    row.exit_code = 2;
    for (const auto& d : e.diagnostics()) row.error += (row.error.empty() ? "" : "; ") + d.str();
    if (row.error.empty()) row.error = e.what();
  } catch (const InputError& e) {
    row.exit_code = 2;
    row.error = e.what();
  } catch (const std::exception& e) {
    row.exit_code = 1;
    row.error = e.what();
  }
  row.peak_rss_mb = runtime::peakRssMb();
  row.wall_seconds = secondsSince(start);
  row.finished = isoNow();
  writeAtomically(run_dir / "row.json", row.toJson().dump(2) + "\n");
  if (row.exit_code != 0 && !row.error.empty()) {
    std::fprintf(stderr, "strata: error: %s\n", row.error.c_str());
  }
  if (abandoned) {
    std::fflush(nullptr);
    std::_Exit(row.exit_code);
  }
  return row.exit_code;
}

void collectRows(const fs::path& dir, SweepDb& db, std::size_t* imported) {
  std::error_code ec;
  const fs::path runs = dir / "runs";
  if (!fs::exists(runs, ec)) return;
  for (const auto& e : fs::recursive_directory_iterator(runs, ec)) {
    if (e.path().filename() != "row.json") continue;
    const RunRow r = RunRow::fromJson(json::parse(readFile(e.path())));
    if (r.exit_code == 130) continue;  // interrupted: not a result
    db.put(r);
    ++*imported;
  }
}

void writeReport(const SweepArgs& args) {
  const fs::path tool = fs::path(selfExe()).parent_path() / "strata-report";
  std::error_code ec;
  if (!fs::exists(tool, ec)) {
    std::fprintf(stderr, "sweep: no %s: report.html not written\n", tool.c_str());
    return;
  }
  const fs::path log = fs::path(args.out_dir) / "report.log";
  const pid_t pid = spawn({tool.string(), "report", args.out_dir}, log);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "sweep: strata report failed: %s\n", lastError(log).c_str());
  } else {
    std::fprintf(stderr, "sweep: wrote %s\n", (fs::path(args.out_dir) / "report.html").c_str());
  }
}

int collect(const SweepArgs& args) {
  const fs::path target = args.out_dir.empty() ? fs::path(args.collect.front()) : fs::path(args.out_dir);
  const fs::path plan_file = target / "plan.json";
  if (!fs::exists(plan_file)) {
    throw InputError("--collect " + target.string() + ": no plan.json (not a sweep folder)");
  }
  const json plan = json::parse(readFile(plan_file));
  SweepDb db(target / "sweep.db");
  db.setSweep(plan["sweep"]);
  std::size_t imported = 0;
  collectRows(target, db, &imported);
  for (const auto& d : args.collect) {
    if (fs::absolute(d).lexically_normal() != fs::absolute(target).lexically_normal()) {
      collectRows(d, db, &imported);
    }
  }
  db.writeCsv(target / "sweep.csv");
  std::size_t failed = 0;
  const auto rows = db.rows();
  for (const auto& r : rows) failed += r.exit_code != 0;
  std::fprintf(stderr, "sweep %s: collected %zu rows into %s (%zu of %zu points in it, %zu failed)\n",
               plan["sweep"]["name"].get<std::string>().c_str(), imported,
               (target / "sweep.db").c_str(), rows.size(), plan["points"].size(), failed);
  SweepArgs a = args;
  a.out_dir = target.string();
  if (args.report) writeReport(a);
  return failed > 0 ? 1 : 0;
}

std::string shellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789_-./=:,+@") == std::string::npos) {
    return s;
  }
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

int runSweep(const SweepArgs& args, const runtime::PluginRegistry& registry) {
  if (!args.collect.empty()) return collect(args);
  if (!args.point.empty()) return runPoint(args, registry);
  const auto start = Clock::now();
  const Loaded l = load(args, registry);
  const SweepFile& s = l.sweep;
  if (args.validate) {
    std::printf("%s: ok (%zu points x datasets = %zu runs)\n", args.file.c_str(), s.points.size(),
                l.instances.size());
    return 0;
  }
  const fs::path dir(args.out_dir);
  fs::create_directories(dir);
  writeAtomically(dir / "plan.json", planJson(s, l.instances).dump(1) + "\n");
  const auto render_start = Clock::now();
  renderScenes(l, args);
  const double render_seconds = secondsSince(render_start);
  SweepDb db(dir / "sweep.db");
  db.setSweep(planJson(s, {})["sweep"]);
  const std::map<std::string, int> recorded = db.recorded();
  std::vector<const Instance*> todo;
  for (const auto& in : l.instances) {
    const auto it = recorded.find(in.key);
    if (it == recorded.end() || (args.retry_failed && it->second != 0)) todo.push_back(&in);
  }
  const std::size_t done_before = l.instances.size() - todo.size();
  std::fprintf(stderr, "sweep %s: %zu points x datasets = %zu runs; %zu recorded already, %zu to run%s\n",
               s.name.c_str(), s.points.size(), l.instances.size(), done_before, todo.size(),
               args.plan ? "" : (", " + std::to_string(args.jobs) + " at a time").c_str());
  const std::string self = selfExe();
  if (args.plan) {
    std::string lines;
    for (const Instance* in : todo) {
      // From this working directory: the pipeline's and the data's relative paths are its.
      lines += "cd " + shellQuote(fs::current_path().string()) + " && " + shellQuote(self) +
               " sweep --out " + shellQuote(fs::absolute(dir).string()) + " --point " + in->key +
               "\n";
    }
    writeAtomically(dir / "plan.txt", lines);
    const std::string slurm =
        "#!/bin/bash\n"
        "# A Slurm job array over the points of plan.txt: sbatch " + (dir / "plan.slurm").string() +
        "\n#SBATCH --job-name=strata-" + s.name + "\n#SBATCH --array=1-" +
        std::to_string(std::max<std::size_t>(todo.size(), 1)) +
        "\n#SBATCH --cpus-per-task=1\n#SBATCH --output=" + fs::absolute(dir).string() +
        "/slurm-%A_%a.log\n"
        "set -euo pipefail\n"
        "eval \"$(sed -n \"${SLURM_ARRAY_TASK_ID}p\" " + shellQuote(fs::absolute(dir / "plan.txt").string()) +
        ")\"\n";
    writeAtomically(dir / "plan.slurm", slurm);
    std::printf("%s\n", (dir / "plan.txt").c_str());
    std::fprintf(stderr,
                 "sweep %s: %zu commands in %s; run them with e.g.\n"
                 "  parallel --joblog %s/joblog --resume-failed -j 2 < %s\n"
                 "then: strata sweep --collect %s\n",
                 s.name.c_str(), todo.size(), (dir / "plan.txt").c_str(), dir.c_str(),
                 (dir / "plan.txt").c_str(), dir.c_str());
    return 0;
  }

  // The local route: the same commands as plan.txt, N at a time.
  std::map<pid_t, std::pair<const Instance*, Clock::time_point>> running;
  std::deque<const Instance*> queue(todo.begin(), todo.end());
  std::size_t ok = 0, failed = 0, interrupted = 0;
  double process_seconds = 0.0, run_seconds = 0.0;
  std::vector<std::string> failures;
  bool forwarded = false;
  bool forwarded_abandon = false;
  std::optional<std::pair<const Instance*, RunRow>> last_done;
  const double setup_seconds = secondsSince(start) - render_seconds;
  const auto runs_start = Clock::now();
  double record_seconds = 0.0;  // reading rows, writing the database
  auto progress = [&](const Instance* last, const RunRow* row) {
    const std::size_t finished = ok + failed;
    const double elapsed = secondsSince(runs_start);
    const double left =
        finished > 0 ? elapsed / static_cast<double>(finished) *
                           static_cast<double>(queue.size() + running.size())
                     : 0.0;
    char line[512];
    std::snprintf(line, sizeof line, "[%zu/%zu] %zu failed, %zu running, %s left", finished,
                  todo.size(), failed, running.size(), finished > 0 ? duration(left).c_str() : "?");
    if (args.tty) {
      std::fprintf(stderr, "\r\033[K%s", line);
    } else if (last != nullptr && args.progress) {
      std::fprintf(stderr, "%s; %s %s on %s (%.1f s)%s\n", line,
                   row->exit_code == 0 ? "ok" : "FAILED", last->point.c_str(),
                   instanceDataset(s.datasets[last->dataset], last->seed).c_str(),
                   row->wall_seconds, row->exit_code == 0 ? "" : (": " + row->error).c_str());
    }
  };
  while (!queue.empty() || !running.empty()) {
    const bool stopping = args.stop != nullptr && args.stop->load();
    if (stopping && !forwarded) {
      for (const auto& [pid, what] : running) kill(pid, SIGINT);
      forwarded = true;
    }
    if (forwarded && !forwarded_abandon && args.abandon != nullptr && args.abandon->load()) {
      // A second Ctrl-C: the runs abandon what they are finishing and end now.
      for (const auto& [pid, what] : running) kill(pid, SIGINT);
      forwarded_abandon = true;
    }
    while (!stopping && !queue.empty() && static_cast<int>(running.size()) < args.jobs) {
      const Instance* in = queue.front();
      queue.pop_front();
      const fs::path run_dir = dir / in->run_dir;
      fs::create_directories(run_dir);
      std::error_code ec;
      fs::remove(run_dir / "row.json", ec);
      const pid_t pid = spawn({self, "sweep", "--out", dir.string(), "--point", in->key},
                              run_dir / "log.txt", /*own_group=*/true);
      running[pid] = {in, Clock::now()};
    }
    // The line for the point that ended last, once its slot is filled again.
    if (last_done) progress(last_done->first, &last_done->second);
    last_done.reset();
    if (running.empty()) break;
    int status = 0;
    rusage ru{};
    const pid_t pid = wait4(-1, &status, 0, &ru);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("wait: ") + std::strerror(errno));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Instance* in = it->second.first;
    const double wall = secondsSince(it->second.second);
    running.erase(it);
    const fs::path run_dir = dir / in->run_dir;
    RunRow row;
    std::error_code ec;
    if (fs::exists(run_dir / "row.json", ec)) {
      row = RunRow::fromJson(json::parse(readFile(run_dir / "row.json")));
    } else {
      // The point's process died before it could say how: record what is known.
      row.key = in->key;
      row.sweep = s.name;
      row.point = in->point;
      row.variants = in->variants;
      row.dataset = instanceDataset(s.datasets[in->dataset], in->seed);
      row.seed = in->seed;
      for (const auto& o : in->overrides) row.overrides.push_back(overrideText(o));
      row.strata_version = STRATA_VERSION;
      row.run_dir = in->run_dir;
      row.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      row.error = WIFSIGNALED(status)
                      ? std::string("killed by signal ") + std::to_string(WTERMSIG(status)) +
                            " (" + strsignal(WTERMSIG(status)) + "); " + lastError(run_dir / "log.txt")
                      : lastError(run_dir / "log.txt");
      row.wall_seconds = wall;
      row.peak_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;
      row.finished = isoNow();
      if (WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) row.exit_code = 130;
    }
    const auto record_start = Clock::now();
    process_seconds += wall;
    run_seconds += row.run_seconds;
    if (row.exit_code == 130) {
      ++interrupted;  // not a result: run again next time
      continue;
    }
    db.put(row);
    record_seconds += secondsSince(record_start);
    if (row.exit_code == 0) {
      ++ok;
    } else {
      ++failed;
      failures.push_back(row.point + " on " + row.dataset + ": " + row.error);
    }
    last_done.emplace(in, row);
  }
  if (last_done) progress(last_done->first, &last_done->second);
  if (args.tty) std::fprintf(stderr, "\n");
  const auto finish_start = Clock::now();
  db.writeCsv(dir / "sweep.csv");
  const bool stopped = interrupted > 0 || (args.stop != nullptr && args.stop->load());
  if (!stopped && args.report) writeReport(args);
  const double finish_seconds = secondsSince(finish_start);
  // The sweep's own cost: what it adds to the runs themselves (each point's runPipelineFile,
  // as `strata run` would spend it): validating every point before anything runs, starting a
  // process per point and reading its row back, the database, the CSV and the report.
  const double per_point = process_seconds - run_seconds;
  const double overhead = setup_seconds + per_point + record_seconds + finish_seconds;
  std::fprintf(stderr,
               "sweep %s: %zu ok, %zu failed, %zu interrupted, %zu recorded before; %s\n",
               s.name.c_str(), ok, failed, interrupted, done_before,
               duration(secondsSince(start)).c_str());
  if (run_seconds > 0) {
    std::fprintf(stderr,
                 "sweep %s: runs %.1f s summed; the sweep's own overhead %.2f s = %.2f %% of "
                 "that (validation %.2f s, point processes %.2f s, database %.2f s, csv and "
                 "report %.2f s); rendering the data %.1f s\n",
                 s.name.c_str(), run_seconds, overhead, 100.0 * overhead / run_seconds,
                 setup_seconds, per_point, record_seconds, finish_seconds, render_seconds);
  }
  for (const auto& f : failures) std::fprintf(stderr, "  failed: %s\n", f.c_str());
  std::fprintf(stderr, "sweep: wrote %s and %s\n", (dir / "sweep.db").c_str(),
               (dir / "sweep.csv").c_str());
  if (stopped) return 130;
  return failed > 0 ? 1 : 0;
}

}  // namespace strata::sweep
