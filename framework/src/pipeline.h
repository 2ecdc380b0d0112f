// Loading a pipeline file: YAML syntax, the pipeline schema, --set overrides,
// stage types, per-stage param schemas (with defaults) and the wiring, all
// checked before anything runs. Every problem is reported with the file, line
// and column it comes from (or the --set flag that caused it).
#pragma once

#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "plugin_registry.h"

namespace strata::runtime {

struct SourceLocation {
  std::string file;  // pipeline file, or "--set" for an override
  int line = 0;      // 1-based; 0 = unknown
  int column = 0;    // 1-based
  std::string str() const;  // "file:line:col"
};

struct Diagnostic {
  SourceLocation where;
  std::string message;
  std::string str() const;  // "file:line:col: error: message"
};

// Bad input found while loading: exit code 2. what() is the first diagnostic.
class PipelineError : public std::runtime_error {
 public:
  explicit PipelineError(std::vector<Diagnostic> diagnostics);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

// "stage_id.output_port" as written in an `in:` map.
struct PortRef {
  std::string stage;
  std::string port;
};

struct StageDecl {
  std::string id;
  std::string type;
  nlohmann::json params = nlohmann::json::object();  // after overrides; defaults once resolved
  std::map<std::string, PortRef> in;                 // input port -> upstream output
  SourceLocation where;                              // the stage's list item
  SourceLocation type_where;
  std::map<std::string, SourceLocation> in_where;      // per input port
  // Per param key; nested keys as "filter.max", list items as "quantiles.1".
  std::map<std::string, SourceLocation> params_where;
  SourceLocation params_block_where;                   // the params map (or the stage)
};

struct PipelineDoc {
  std::string file;
  std::string name;
  int version = 1;
  std::vector<StageDecl> stages;
};

// One `--set key=value`: `stage.param=value`, `stage.param.sub=value`,
// `stage.type=TYPE` or `stage.in.PORT=UPSTREAM.PORT` (rewires an input; checked
// like the file's wiring, and its errors name the flag). A param value is parsed
// as YAML (`5`, `0.5`, `true`, `[0.25, 0.75]`, `text`).
struct Override {
  std::string key;
  std::string value;
  // Where it was written, for its diagnostics: empty file for the command line ("--set"); a
  // sweep file's line and column for a sweep's overrides.
  SourceLocation where;
};
Override parseOverride(const std::string& text);  // throws PipelineError on a malformed flag

// Reads and checks the file against schemas/pipeline.schema.json, then applies
// overrides. Throws PipelineError.
PipelineDoc loadPipelineFile(const std::filesystem::path& file,
                             const std::vector<Override>& overrides = {});
// Same, from text in memory (tests); `name` stands in for the file name.
PipelineDoc loadPipelineText(const std::string& text, const std::string& name,
                             const std::vector<Override>& overrides = {});

struct Edge {
  int from_stage = -1;
  int from_port = -1;  // index into that stage's spec outputs
  int to_stage = -1;
  int to_port = -1;  // index into this stage's spec inputs
};

struct ResolvedPipeline {
  PipelineDoc doc;
  std::vector<const StageType*> types;  // per stage, parallel to doc.stages
  std::vector<Edge> edges;
  std::vector<int> order;  // a topological order of the stages (sources first, stable by file order)
};

// Checks stage types (suggesting close names), params against each stage's
// schema (unknown keys are errors; defaults filled), and the wiring: unknown
// stage or port, message type mismatch, missing required input, duplicate id,
// cycle. Throws PipelineError listing every problem found.
ResolvedPipeline resolvePipeline(PipelineDoc doc, const PluginRegistry& registry);

// Loads the code of every plugin library the pipeline's stages come from (PluginLibrary::load:
// first in a child process), before anything runs. Throws PipelineError naming, at each
// affected stage's type, the library and why it cannot be loaded. `strata run` and `strata
// info` call it; `validate` and `graph` do not: of a plugin's code they run only its stages'
// cross-param checks (StageSpec::check_params), in a child process.
void loadStageLibraries(const ResolvedPipeline& pipeline);

// Graphviz DOT of a resolved pipeline: one node per stage, one edge per wire,
// labelled with ports and message types.
std::string toDot(const ResolvedPipeline& pipeline);

}  // namespace strata::runtime
