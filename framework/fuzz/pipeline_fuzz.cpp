// libFuzzer harness: a pipeline file through to validation, as `strata validate` checks it:
// YAML to JSON with positions (yaml_json.h, its limits), the pipeline schema, then resolution
// against a registry of in-harness stage types (types, params against their JSON Schemas,
// wiring, cycles). Inputs: fuzz/pipeline/ (the seeds use these stage types).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "pipeline.h"
#include "plugin_registry.h"
#include "strata/plugin.h"

namespace {

using namespace strata;

struct Source : strata::Source {
  static StageSpec spec() {
    StageSpec s;
    s.type = "f.source";
    s.outputs = {{"scan", "LaserScan", true, ""}, {"odom", "Odometry", true, ""}};
    s.params_schema = R"({"type": "object", "properties": {
        "path": {"type": "string", "default": "data"},
        "rate": {"type": "number", "exclusiveMinimum": 0, "default": 10},
        "strict": {"type": "boolean", "default": false}}})";
    return s;
  }
  bool produce() override { return false; }
};

struct Matcher : Stage {
  static StageSpec spec() {
    StageSpec s;
    s.type = "f.matcher";
    s.inputs = {{"scan", "LaserScan", true, ""}, {"odom", "Odometry", false, ""}};
    s.outputs = {{"pose", "Pose2D", true, ""}};
    s.params_schema = R"({"type": "object", "properties": {
        "iterations": {"type": "integer", "minimum": 1, "maximum": 1000, "default": 20},
        "quantiles": {"type": "array", "items": {"type": "number"}, "minItems": 2,
                      "maxItems": 2, "default": [0.25, 0.75]},
        "mode": {"type": "string", "enum": ["fast", "exact"], "default": "fast"},
        "filter": {"type": "object", "additionalProperties": false, "properties": {
            "min": {"type": "number", "default": 0.1},
            "max": {"type": "number"}}}}})";
    return s;
  }
};

struct Sink : Stage {
  static StageSpec spec() {
    StageSpec s;
    s.type = "f.sink";
    s.inputs = {{"pose", "Pose2D", true, ""}, {"scan", "LaserScan", false, ""}};
    s.params_schema = R"({"type": "object", "properties": {
        "path": {"type": "string", "default": "out.tum"}}})";
    return s;
  }
};

const runtime::PluginRegistry& registry() {
  static const runtime::PluginRegistry r = [] {
    using Factories = detail::StageFactories<Source, Matcher, Sink>;
    static const StrataPluginDescriptor descriptor = {
        kPluginAbiVersion, "pipeline_fuzz", "0.0.1", Factories::kList,
        sizeof(Factories::kList) / sizeof(StageFactory)};
    runtime::PluginRegistry out;
    out.addBuiltin(descriptor);
    return out;
  }();
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  strata::fuzz::refused([&] {
    runtime::PipelineDoc doc = runtime::loadPipelineText(text, "input.yaml");
    runtime::resolvePipeline(std::move(doc), registry());
  });
  return 0;
}
