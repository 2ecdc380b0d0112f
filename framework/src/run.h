// The run as a library call: what `strata run` does, for `strata sweep`, tests and embedders.
//
//   PipelineRun r = runPipelineFile("pipelines/paper_2p5d.yaml", {"depth.type=stereo.sgbm"}, o);
//   nlohmann::json m = runMetrics(r);   // what `strata run --metrics FILE` writes
//
// Bad input (a malformed override, a pipeline that does not resolve, a plugin that does not
// load) throws PipelineError before anything runs; a failure during the run is in
// result.exit_code and result.error, as for runPipeline().
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "executor.h"
#include "pipeline.h"
#include "plugin_registry.h"

namespace strata::runtime {

// `--set` texts parsed; throws PipelineError listing every malformed one.
std::vector<Override> parseOverrides(const std::vector<std::string>& sets);

// Loads the file with its overrides and resolves it against the registry (every load-time
// check); throws PipelineError.
ResolvedPipeline loadAndResolve(const std::filesystem::path& file,
                                const std::vector<std::string>& overrides,
                                const PluginRegistry& registry);

struct PipelineRun {
  std::filesystem::path file;
  std::vector<std::string> overrides;
  ResolvedPipeline pipeline;
  RunResult result;
  double peak_rss_mb = 0.0;  // the process's peak resident memory at the run's end
};

// Loads, resolves, loads the stage libraries and runs. The registry overload uses one the
// caller loaded; the other loads the default search path (PluginRegistry::defaultSearchPath).
PipelineRun runPipelineFile(const std::filesystem::path& file,
                            const std::vector<std::string>& overrides, const RunOptions& options,
                            const PluginRegistry& registry);
PipelineRun runPipelineFile(const std::filesystem::path& file,
                            const std::vector<std::string>& overrides, const RunOptions& options);

// The run's metrics as one JSON object (docs/sweeps.md, "Run metrics"): the run's identity
// (version, pipeline, overrides, the plugins its stages came from), its outcome, wall time,
// peak memory, and every stage's figures: "metrics" {"STAGE.NAME": value} from
// StageContext::metric, "counters" {"STAGE.NAME": n}, "busy_seconds" {"STAGE": s}, and
// "stages" with the same per stage.
nlohmann::json runMetrics(const PipelineRun& run);

// The resolved pipeline as canonical JSON (every stage's id, type, params with defaults
// filled, and wiring; no source positions): equal for runs that compute the same thing,
// whatever the file's formatting or the way an override was spelled. Sweeps hash it.
nlohmann::json canonicalPipeline(const ResolvedPipeline& pipeline);

// This process's peak resident set size in MiB (getrusage).
double peakRssMb();

}  // namespace strata::runtime
