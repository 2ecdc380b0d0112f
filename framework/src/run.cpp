#include "run.h"

#include <sys/resource.h>

#include <map>

namespace strata::runtime {

std::vector<Override> parseOverrides(const std::vector<std::string>& sets) {
  std::vector<Override> overrides;
  std::vector<Diagnostic> bad;
  for (const auto& s : sets) {
    try {
      overrides.push_back(parseOverride(s));
    } catch (const PipelineError& e) {
      for (const auto& d : e.diagnostics()) bad.push_back(d);
    }
  }
  if (!bad.empty()) throw PipelineError(bad);
  return overrides;
}

ResolvedPipeline loadAndResolve(const std::filesystem::path& file,
                                const std::vector<std::string>& overrides,
                                const PluginRegistry& registry) {
  PipelineDoc doc = loadPipelineFile(file, parseOverrides(overrides));
  return resolvePipeline(std::move(doc), registry);
}

PipelineRun runPipelineFile(const std::filesystem::path& file,
                            const std::vector<std::string>& overrides, const RunOptions& options,
                            const PluginRegistry& registry) {
  PipelineRun run;
  run.file = file;
  run.overrides = overrides;
  run.pipeline = loadAndResolve(file, overrides, registry);
  loadStageLibraries(run.pipeline);
  run.result = runPipeline(run.pipeline, options);
  run.peak_rss_mb = peakRssMb();
  return run;
}

PipelineRun runPipelineFile(const std::filesystem::path& file,
                            const std::vector<std::string>& overrides,
                            const RunOptions& options) {
  PluginRegistry registry;
  registry.loadDirectories(PluginRegistry::defaultSearchPath());
  return runPipelineFile(file, overrides, options, registry);
}

nlohmann::json runMetrics(const PipelineRun& run) {
  const RunResult& r = run.result;
  nlohmann::json plugins = nlohmann::json::object();
  for (const StageType* t : run.pipeline.types) {
    if (t != nullptr && !t->plugin_name.empty()) plugins[t->plugin_name] = t->plugin_version;
  }
  nlohmann::json metrics = nlohmann::json::object();
  nlohmann::json counters = nlohmann::json::object();
  nlohmann::json busy = nlohmann::json::object();
  nlohmann::json stages = nlohmann::json::array();
  for (const StageStats& s : r.stages) {
    nlohmann::json st = {{"id", s.id},
                         {"type", s.type},
                         {"received", s.received},
                         {"emitted", s.emitted},
                         {"busy_seconds", s.busy_seconds},
                         {"counters", s.counters},
                         {"metrics", nlohmann::json::object()}};
    for (const auto& [k, v] : s.metrics) {
      st["metrics"][k] = v;
      metrics[s.id + "." + k] = v;
    }
    for (const auto& [k, v] : s.counters) counters[s.id + "." + k] = v;
    busy[s.id] = s.busy_seconds;
    stages.push_back(std::move(st));
  }
  return {{"strata_version", STRATA_VERSION},
          {"pipeline", run.pipeline.doc.name},
          {"file", run.file.string()},
          {"overrides", run.overrides},
          {"plugins", plugins},
          {"exit_code", r.exit_code},
          {"partial", r.partial},
          {"error", r.error},
          {"unfinished", r.unfinished},
          {"abandoned_calls", r.abandoned_calls},
          {"events", r.events},
          {"wall_seconds", r.wall_seconds},
          {"peak_rss_mb", run.peak_rss_mb},
          {"metrics", metrics},
          {"counters", counters},
          {"busy_seconds", busy},
          {"stages", stages}};
}

nlohmann::json canonicalPipeline(const ResolvedPipeline& pipeline) {
  nlohmann::json stages = nlohmann::json::array();
  for (const StageDecl& s : pipeline.doc.stages) {
    nlohmann::json in = nlohmann::json::object();
    for (const auto& [port, ref] : s.in) in[port] = ref.stage + "." + ref.port;
    stages.push_back({{"id", s.id}, {"type", s.type}, {"params", s.params}, {"in", in}});
  }
  return {{"pipeline", pipeline.doc.name}, {"version", pipeline.doc.version}, {"stages", stages}};
}

double peakRssMb() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: KiB
}

}  // namespace strata::runtime
