// Pipeline loading: YAML typing and positions, the pipeline schema, --set
// overrides, and resolution against a registry (types, params, wiring, order).
// Every error test checks the message and the line it points at.
#include "pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "strata/plugin.h"
#include "yaml_json.h"

namespace strata::runtime {
namespace {

using nlohmann::json;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::SizeIs;
using ::testing::StartsWith;

// In-test stage types: a source of scans and odometry, a scan matcher with
// params, a pose relay (two interchangeable types) and a mapper.
struct ScanSource : Source {
  static StageSpec spec() {
    StageSpec s;
    s.type = "t.scan_source";
    s.outputs = {{"scan", "LaserScan", true, ""}, {"odom", "Odometry", true, ""}};
    s.params_schema = R"({"type": "object", "properties": {
        "path": {"type": "string", "default": "data"},
        "rate": {"type": "number", "default": 10}}})";
    return s;
  }
  bool produce() override { return false; }
};

struct Matcher : Stage {
  static StageSpec spec() {
    StageSpec s;
    s.type = "t.matcher";
    s.inputs = {{"scan", "LaserScan", true, ""}, {"odom", "Odometry", false, ""}};
    s.outputs = {{"pose", "Pose2D", true, ""}};
    s.params_schema = R"({"type": "object", "properties": {
        "iterations": {"type": "integer", "minimum": 1, "default": 20},
        "quantiles": {"type": "array", "items": {"type": "number"}, "default": [0.25, 0.75]},
        "filter": {"type": "object", "properties": {
            "min": {"type": "number", "default": 0.1},
            "max": {"type": "number"}}}}})";
    return s;
  }
};

struct Relay : Stage {
  static StageSpec spec() {
    StageSpec s;
    s.type = "t.relay";
    s.inputs = {{"in", "Pose2D", true, ""}};
    s.outputs = {{"out", "Pose2D", true, ""}};
    return s;  // no params
  }
};

struct RelayAlt : Stage {
  static StageSpec spec() {
    StageSpec s = Relay::spec();
    s.type = "t.relay_alt";
    s.params_schema = R"({"type": "object", "properties": {"gain": {"type": "number",
                                                                     "default": 2}}})";
    return s;
  }
};

struct Mapper : Stage {
  static StageSpec spec() {
    StageSpec s;
    s.type = "t.mapper";
    s.inputs = {{"scan", "LaserScan", true, ""}, {"pose", "Pose2D", true, ""}};
    s.outputs = {{"map", "OccupancyGrid2D", true, ""}};
    return s;
  }
};

// One registry for the whole test program: resolved pipelines point into it.
const PluginRegistry& registry() {
  static const PluginRegistry r = [] {
    using Factories = detail::StageFactories<ScanSource, Matcher, Relay, RelayAlt, Mapper>;
    static const StrataPluginDescriptor descriptor = {
        kPluginAbiVersion, "pipeline_test", "0.0.1", Factories::kList,
        sizeof(Factories::kList) / sizeof(StageFactory)};
    PluginRegistry out;
    out.addBuiltin(descriptor);
    return out;
  }();
  return r;
}

// A valid pipeline. Line numbers matter: tests below edit single lines.
const char kPipeline[] = R"yaml(pipeline: demo
stages:
  - id: log
    type: t.scan_source
  - id: slam
    type: t.matcher
    in: {scan: log.scan, odom: log.odom}
    params: {iterations: 5}
  - id: relay
    type: t.relay
    in: {in: slam.pose}
  - id: map
    type: t.mapper
    in:
      scan: log.scan
      pose: relay.out
)yaml";

// kPipeline with line `line` (1-based) replaced by `text`.
std::string withLine(int line, const std::string& text) {
  std::string out;
  int n = 1;
  std::string::size_type begin = 0;
  const std::string src = kPipeline;
  while (begin < src.size()) {
    const auto end = src.find('\n', begin);
    const std::string current = src.substr(begin, end - begin);
    out += (n == line ? text : current) + "\n";
    ++n;
    begin = end + 1;
  }
  return out;
}

std::vector<Diagnostic> loadErrors(const std::string& text,
                                   const std::vector<Override>& overrides = {}) {
  try {
    loadPipelineText(text, "p.yaml", overrides);
  } catch (const PipelineError& e) {
    EXPECT_FALSE(e.diagnostics().empty());
    EXPECT_EQ(std::string(e.what()), e.diagnostics().front().str());
    return e.diagnostics();
  }
  ADD_FAILURE() << "loading did not fail";
  return {};
}

std::vector<Diagnostic> resolveErrors(const std::string& text,
                                      const std::vector<Override>& overrides = {}) {
  PipelineDoc doc = loadPipelineText(text, "p.yaml", overrides);
  try {
    resolvePipeline(std::move(doc), registry());
  } catch (const PipelineError& e) {
    EXPECT_FALSE(e.diagnostics().empty());
    EXPECT_EQ(std::string(e.what()), e.diagnostics().front().str());
    return e.diagnostics();
  }
  ADD_FAILURE() << "resolving did not fail";
  return {};
}

ResolvedPipeline resolve(const std::string& text, const std::vector<Override>& overrides = {}) {
  return resolvePipeline(loadPipelineText(text, "p.yaml", overrides), registry());
}

// ---------------------------------------------------------------- YAML -> JSON

TEST(YamlJson, PlainScalarsFollowTheCoreSchema) {
  const YamlJson y = parseYaml(R"yaml(
a: 42
b: -7
c: 0x1F
d: 0o17
e: 0.5
f: 1e3
g: .inf
h: -.inf
i: .nan
j: true
k: False
l: ~
m: null
n:
o: yes
p: 1_000
q: abc
r: 99999999999999999999999
)yaml");
  const json& v = y.value;
  EXPECT_EQ(v["a"], 42);
  EXPECT_TRUE(v["a"].is_number_integer());
  EXPECT_EQ(v["b"], -7);
  EXPECT_EQ(v["c"], 31);
  EXPECT_EQ(v["d"], 15);
  EXPECT_EQ(v["e"], 0.5);
  EXPECT_TRUE(v["f"].is_number_float());
  EXPECT_EQ(v["f"], 1000.0);
  EXPECT_TRUE(std::isinf(v["g"].get<double>()) && v["g"].get<double>() > 0);
  EXPECT_TRUE(std::isinf(v["h"].get<double>()) && v["h"].get<double>() < 0);
  EXPECT_TRUE(std::isnan(v["i"].get<double>()));
  EXPECT_EQ(v["j"], true);
  EXPECT_EQ(v["k"], false);
  EXPECT_TRUE(v["l"].is_null());
  EXPECT_TRUE(v["m"].is_null());
  EXPECT_TRUE(v["n"].is_null());
  EXPECT_EQ(v["o"], "yes");  // YAML 1.1 booleans are plain strings in 1.2
  EXPECT_EQ(v["p"], "1_000");
  EXPECT_EQ(v["q"], "abc");
  EXPECT_TRUE(v["r"].is_number_float());
}

TEST(YamlJson, QuotedAndTaggedScalars) {
  const YamlJson y = parseYaml(R"yaml(
a: "42"
b: 'true'
c: "null"
d: |
  5
e: !!str 7
f: !!float 3
g: !!int "12"
)yaml");
  const json& v = y.value;
  EXPECT_EQ(v["a"], "42");
  EXPECT_EQ(v["b"], "true");
  EXPECT_EQ(v["c"], "null");
  EXPECT_EQ(v["d"], "5\n");
  EXPECT_EQ(v["e"], "7");
  EXPECT_TRUE(v["f"].is_number_float());
  EXPECT_EQ(v["f"], 3.0);
  EXPECT_EQ(v["g"], 12);
}

TEST(YamlJson, RecordsOneBasedPositions) {
  const YamlJson y = parseYaml("a: 1\nlist:\n  - x\n  - {k: v}\n");
  EXPECT_EQ(y.key_at.at("/a").line, 1);
  EXPECT_EQ(y.key_at.at("/a").column, 1);
  EXPECT_EQ(y.value_at.at("/a").column, 4);
  EXPECT_EQ(y.value_at.at("/list/1").line, 4);
  EXPECT_EQ(y.value_at.at("/list/1").column, 5);
  EXPECT_EQ(y.key_at.at("/list/1/k").column, 6);
  // An unknown path resolves to its nearest known ancestor.
  const YamlMark m = y.locate({"list", "1", "missing"});
  EXPECT_EQ(m.line, 4);
  EXPECT_EQ(m.column, 6 - 1);
}

TEST(YamlJson, DuplicateKeysAreProblems) {
  const YamlJson y = parseYaml("a: 1\nb: 2\na: 3\n");
  ASSERT_THAT(y.problems, SizeIs(1));
  EXPECT_EQ(y.problems[0].where.line, 3);
  EXPECT_EQ(y.problems[0].message, "duplicate key \"a\" (first at line 1)");
  EXPECT_EQ(y.value["a"], 1);  // the first is kept
}

// Issue 16: text that is not UTF-8 is refused where it is, in values and keys (the fuzzer's
// find: valijson's string length read past a run of continuation bytes; the input is
// framework/fuzz/sweep/regressions/valijson_utf8_overread.yaml). Well-formed multi-byte text
// passes.
TEST(YamlJson, TextThatIsNotUtf8IsRefusedAtItsPlace) {
  for (const std::string bad : {std::string("a: 1\nb: x\x80\x80\x80\x80\x80\x80\x80y\n"),
                                std::string("a: 1\nb: \xC0\xAF\n"),          // overlong '/'
                                std::string("a: 1\nb: \xED\xA0\x80\n"),      // a surrogate
                                std::string("a: 1\nb: \xF4\x90\x80\x80\n"),  // beyond U+10FFFF
                                std::string("a: 1\n\xFFkey: 2\n")}) {
    SCOPED_TRACE(bad);
    try {
      parseYaml(bad);
      FAIL() << "accepted";
    } catch (const YamlSyntaxError& e) {
      EXPECT_EQ(e.where.line, 2);
      EXPECT_THAT(e.message, HasSubstr("not UTF-8"));
    }
  }
  const YamlJson good = parseYaml("name: \"K\xC3\xBCmmerle \xE2\x80\x94 \xF0\x9F\x98\x80\"\n");
  EXPECT_EQ(good.value["name"], "K\xC3\xBCmmerle \xE2\x80\x94 \xF0\x9F\x98\x80");
}

TEST(YamlJson, SyntaxErrorHasPosition) {
  try {
    parseYaml("a: 1\nb: c: d\n");
    FAIL() << "no syntax error";
  } catch (const YamlSyntaxError& e) {
    EXPECT_EQ(e.where.line, 2);
    EXPECT_EQ(e.where.column, 5);
    EXPECT_EQ(e.message, "illegal map value");
  }
}

// --------------------------------------------------------------- valid files

TEST(Pipeline, LoadsAndResolvesAValidFile) {
  const ResolvedPipeline r = resolve(kPipeline);
  ASSERT_THAT(r.doc.stages, SizeIs(4));
  EXPECT_EQ(r.doc.name, "demo");
  EXPECT_EQ(r.doc.version, 1);
  EXPECT_EQ(r.doc.file, "p.yaml");
  const StageDecl& slam = r.doc.stages[1];
  EXPECT_EQ(slam.id, "slam");
  EXPECT_EQ(slam.type, "t.matcher");
  EXPECT_EQ(slam.where.line, 5);
  EXPECT_EQ(slam.type_where.line, 6);
  EXPECT_EQ(slam.type_where.column, 11);
  EXPECT_EQ(slam.in.at("odom").stage, "log");
  EXPECT_EQ(slam.in.at("odom").port, "odom");
  EXPECT_EQ(slam.in_where.at("odom").line, 7);
  EXPECT_EQ(slam.params_where.at("iterations").line, 8);
  EXPECT_EQ(r.doc.stages[3].in_where.at("pose").line, 16);
  ASSERT_THAT(r.types, SizeIs(4));
  EXPECT_EQ(r.types[3]->spec.type, "t.mapper");
  EXPECT_THAT(r.order, ElementsAre(0, 1, 2, 3));

  // Edges in file order; ports are indices into the specs.
  ASSERT_THAT(r.edges, SizeIs(5));
  // slam.odom (input 1) <- log.odom (output 1)
  const auto odom = std::find_if(r.edges.begin(), r.edges.end(),
                                 [](const Edge& e) { return e.to_stage == 1 && e.to_port == 1; });
  ASSERT_NE(odom, r.edges.end());
  EXPECT_EQ(odom->from_stage, 0);
  EXPECT_EQ(odom->from_port, 1);
  // map.pose (input 1) <- relay.out (output 0)
  const auto pose = std::find_if(r.edges.begin(), r.edges.end(),
                                 [](const Edge& e) { return e.to_stage == 3 && e.to_port == 1; });
  ASSERT_NE(pose, r.edges.end());
  EXPECT_EQ(pose->from_stage, 2);
  EXPECT_EQ(pose->from_port, 0);
}

TEST(Pipeline, OrderIsTopologicalAndStableByFileOrder) {
  const ResolvedPipeline r = resolve(R"yaml(pipeline: backwards
stages:
  - id: map
    type: t.mapper
    in: {scan: log.scan, pose: relay.out}
  - id: relay
    type: t.relay
    in: {in: slam.pose}
  - id: other_log
    type: t.scan_source
  - id: slam
    type: t.matcher
    in: {scan: log.scan}
  - id: log
    type: t.scan_source
)yaml");
  // Sources first (other_log before log: file order), then each stage after its inputs.
  EXPECT_THAT(r.order, ElementsAre(2, 4, 3, 1, 0));
}

TEST(Pipeline, DefaultsAreFilledIntoParams) {
  const ResolvedPipeline r = resolve(withLine(8, "    params: {filter: {max: 2}}"));
  EXPECT_EQ(r.doc.stages[0].params, json::parse(R"({"path": "data", "rate": 10})"));
  EXPECT_EQ(r.doc.stages[1].params, json::parse(R"({"iterations": 20, "quantiles": [0.25, 0.75],
                            "filter": {"min": 0.1, "max": 2}})"));
  EXPECT_EQ(r.doc.stages[2].params, json::object());  // a stage without params
}

// --------------------------------------------------------------- file errors

TEST(PipelineErrors, MissingFile) {
  try {
    loadPipelineFile("/nonexistent/strata/p.yaml");
    FAIL() << "no error";
  } catch (const PipelineError& e) {
    EXPECT_STREQ(e.what(),
                 "error: cannot read /nonexistent/strata/p.yaml: No such file or directory");
    ASSERT_THAT(e.diagnostics(), SizeIs(1));
  }
}

TEST(PipelineErrors, EmptyFile) {
  for (const char* text : {"", "\n\n", "# only a comment\n"}) {
    const auto d = loadErrors(text);
    ASSERT_THAT(d, SizeIs(1));
    EXPECT_EQ(d[0].str(), "p.yaml: error: empty pipeline file");
    EXPECT_EQ(d[0].where.line, 0);
  }
}

TEST(PipelineErrors, YamlSyntaxError) {
  const auto d = loadErrors(withLine(6, "    type: t.matcher: oops"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.file, "p.yaml");
  EXPECT_EQ(d[0].where.line, 6);
  EXPECT_GT(d[0].where.column, 0);
  EXPECT_EQ(d[0].message, "YAML syntax error: illegal map value");
  EXPECT_THAT(d[0].str(), StartsWith("p.yaml:6:"));
}

TEST(PipelineErrors, DuplicateYamlKey) {
  const auto d = loadErrors(withLine(7, "    type: t.relay"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 7);
  EXPECT_EQ(d[0].where.column, 5);
  EXPECT_EQ(d[0].message, "duplicate key \"type\" (first at line 6)");
}

// ------------------------------------------------------------- schema errors

TEST(PipelineErrors, UnknownTopLevelKey) {
  const auto d = loadErrors(withLine(1, "pipeline: demo\ndescripton: typo"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 2);
  EXPECT_EQ(d[0].where.column, 1);
  EXPECT_EQ(d[0].message,
            "unknown key \"descripton\"; did you mean \"description\"? (allowed: description, "
            "pipeline, stages, version)");
}

TEST(PipelineErrors, UnknownStageKey) {
  const auto d = loadErrors(withLine(8, "    parms: {iterations: 5}"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 8);
  EXPECT_THAT(d[0].message,
              StartsWith("stages[1]: unknown key \"parms\"; did you mean \"params\"?"));
}

TEST(PipelineErrors, SchemaWrongType) {
  const auto d = loadErrors(withLine(1, "pipeline: demo\nversion: one"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 2);
  EXPECT_EQ(d[0].message, "version: expected integer, got string \"one\"");
  EXPECT_EQ(d[0].str(), "p.yaml:2:1: error: version: expected integer, got string \"one\"");
}

TEST(PipelineErrors, SchemaCollectsEveryViolation) {
  const auto d = loadErrors(R"yaml(pipeline: demo
stages:
  - id: 5
    type: t.relay
  - type: Not-A-Type
    in: {in: nodot}
)yaml");
  ASSERT_THAT(d, SizeIs(4));
  // In file order.
  EXPECT_EQ(d[0].where.line, 3);
  EXPECT_EQ(d[0].message, "stages[0].id: expected string, got integer 5");
  EXPECT_EQ(d[1].where.line, 5);
  EXPECT_THAT(d[1].message, StartsWith("stages[1].type: string \"Not-A-Type\" does not match"));
  EXPECT_EQ(d[2].where.line, 5);
  EXPECT_EQ(d[2].message, "stages[1]: missing required key \"id\"");
  EXPECT_EQ(d[3].where.line, 6);
  EXPECT_THAT(d[3].message, StartsWith("stages[1].in.in: string \"nodot\" does not match"));
}

TEST(PipelineErrors, MissingStages) {
  const auto d = loadErrors("pipeline: demo\n");
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 1);
  EXPECT_EQ(d[0].message, "missing required key \"stages\"");
}

TEST(PipelineErrors, EmptyStageList) {
  const auto d = loadErrors("pipeline: demo\nstages: []\n");
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 2);
  EXPECT_EQ(d[0].message, "stages: must have at least 1 item, got array []");
}

TEST(PipelineErrors, NotAMap) {
  const auto d = loadErrors("- just\n- a list\n");
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 1);
  EXPECT_EQ(d[0].message, "expected object, got array [\"just\", \"a list\"]");
}

TEST(PipelineErrors, SecondYamlDocument) {
  const auto d = loadErrors(std::string(kPipeline) + "---\npipeline: other\n");
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 18);
  EXPECT_EQ(d[0].message, "a second YAML document (after ---) is not allowed here");
}

// ------------------------------------------------------------ resolve errors

TEST(PipelineErrors, UnknownStageTypeSuggestsClosest) {
  const auto d = resolveErrors(withLine(6, "    type: t.matchr"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 6);
  EXPECT_EQ(d[0].where.column, 11);
  EXPECT_EQ(d[0].message, "unknown stage type 't.matchr'; did you mean 't.matcher'?");
}

TEST(PipelineErrors, UnknownInputPort) {
  const auto d = resolveErrors(withLine(7, "    in: {scna: log.scan, odom: log.odom}"));
  ASSERT_THAT(d, SizeIs(2));
  EXPECT_EQ(d[0].where.line, 5);  // the stage: its required scan is not wired
  EXPECT_EQ(d[0].message,
            "stage 'slam' (t.matcher): required input 'scan' (LaserScan) is not wired");
  EXPECT_EQ(d[1].where.line, 7);
  EXPECT_EQ(d[1].message,
            "stage 'slam' (t.matcher) has no input port 'scna'; did you mean 'scan'? (inputs: "
            "scan, odom)");
}

TEST(PipelineErrors, UnknownUpstreamPort) {
  const auto d = resolveErrors(withLine(16, "      pose: relay.output"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 16);
  EXPECT_EQ(d[0].where.column, 7);
  EXPECT_EQ(d[0].message,
            "input 'pose' of stage 'map': stage 'relay' (t.relay) has no output port 'output'; "
            "did you mean 'out'? (outputs: out)");
}

TEST(PipelineErrors, UnknownUpstreamStage) {
  const auto d = resolveErrors(withLine(15, "      scan: lg.scan"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 15);
  EXPECT_EQ(d[0].message,
            "input 'scan' of stage 'map': no stage 'lg' in the pipeline; did you mean 'log'?");
}

TEST(PipelineErrors, MessageTypeMismatch) {
  const auto d = resolveErrors(withLine(7, "    in: {scan: log.odom}"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 7);
  EXPECT_EQ(d[0].message,
            "stage 'slam': port scan expects LaserScan but log.odom carries Odometry");
}

TEST(PipelineErrors, MissingRequiredInput) {
  const auto d = resolveErrors(withLine(16, ""));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 12);
  EXPECT_EQ(d[0].message, "stage 'map' (t.mapper): required input 'pose' (Pose2D) is not wired");
}

TEST(PipelineErrors, DuplicateStageId) {
  const auto d = resolveErrors(withLine(9, "  - id: slam"));
  // The second "slam" is a relay wired from the first; map's relay.out is now unknown.
  ASSERT_THAT(d, SizeIs(2));
  EXPECT_EQ(d[0].where.line, 9);
  EXPECT_EQ(d[0].message, "duplicate stage id 'slam' (first defined at line 5)");
  EXPECT_EQ(d[1].where.line, 16);
  EXPECT_THAT(d[1].message, HasSubstr("no stage 'relay' in the pipeline"));
}

TEST(PipelineErrors, CycleNamesItsStages) {
  const auto d = resolveErrors(R"yaml(pipeline: loop
stages:
  - id: src
    type: t.scan_source
  - id: b
    type: t.relay
    in: {in: a.out}
  - id: a
    type: t.relay
    in: {in: b.out}
  - id: after
    type: t.relay
    in: {in: a.out}
)yaml");
  ASSERT_THAT(d, SizeIs(1));  // "after" is downstream of the cycle, not part of it
  EXPECT_EQ(d[0].where.line, 7);
  EXPECT_EQ(d[0].message, "cycle: b -> a -> b");
}

TEST(PipelineErrors, SelfLoopIsACycle) {
  const auto d = resolveErrors(R"yaml(pipeline: loop
stages:
  - id: a
    type: t.relay
    in: {in: a.out}
)yaml");
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 5);
  EXPECT_EQ(d[0].message, "cycle: a -> a");
}

TEST(PipelineErrors, UnknownParamKey) {
  const auto d = resolveErrors(withLine(8, "    params: {iteratons: 5}"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 8);
  EXPECT_EQ(d[0].where.column, 14);
  EXPECT_EQ(d[0].message,
            "slam: unknown key \"iteratons\"; did you mean \"iterations\"? (allowed: filter, "
            "iterations, quantiles)");
}

TEST(PipelineErrors, ParamsOnAStageWithoutParams) {
  const auto d = resolveErrors(withLine(11, "    in: {in: slam.pose}\n    params: {gain: 3}"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 12);
  EXPECT_EQ(d[0].message, "relay: unknown key \"gain\" (no keys are allowed here)");
}

TEST(PipelineErrors, WrongParamType) {
  const auto d = resolveErrors(withLine(8, "    params: {iterations: abc}"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 8);
  EXPECT_EQ(d[0].str(),
            "p.yaml:8:14: error: slam.iterations: expected integer, got string \"abc\"");
}

TEST(PipelineErrors, NestedParamErrorPointsAtItsOwnLine) {
  const auto d = resolveErrors(withLine(8,
                                        "    params:\n"
                                        "      filter:\n"
                                        "        min: 0.5\n"
                                        "        max: high\n"
                                        "      quantiles: [0.1, x]"));
  ASSERT_THAT(d, SizeIs(2));
  EXPECT_EQ(d[0].where.line, 11);
  EXPECT_EQ(d[0].message, "slam.filter.max: expected number, got string \"high\"");
  EXPECT_EQ(d[1].where.line, 12);
  EXPECT_EQ(d[1].where.column, 24);
  EXPECT_EQ(d[1].message, "slam.quantiles.1: expected number, got string \"x\"");
}

TEST(PipelineErrors, EveryProblemIsReportedInFileOrder) {
  std::string text = withLine(13, "    type: t.maper");
  text = text.substr(0, text.find("  - id: slam")) + "  - id: slam\n    type: t.matcher\n" +
         "    in: {scan: log.scan}\n    params: {iterations: 0}\n" +
         text.substr(text.find("  - id: relay"));
  const auto d = resolveErrors(text);
  ASSERT_THAT(d, SizeIs(2));
  EXPECT_EQ(d[0].where.line, 8);
  EXPECT_EQ(d[0].message, "slam.iterations: must be >= 1, got integer 0");
  EXPECT_EQ(d[1].where.line, 13);
  EXPECT_EQ(d[1].message, "unknown stage type 't.maper'; did you mean 't.mapper'?");
}

// ----------------------------------------------------------------- overrides

TEST(Overrides, ParseOverride) {
  const Override o = parseOverride("slam.filter.max=[0.25, 0.75]");
  EXPECT_EQ(o.key, "slam.filter.max");
  EXPECT_EQ(o.value, "[0.25, 0.75]");
  EXPECT_EQ(parseOverride("a.b=x=y").value, "x=y");  // the first '=' splits
  EXPECT_EQ(parseOverride("a.b=").value, "");
}

TEST(Overrides, MalformedFlag) {
  for (const char* text : {"iterations", "slam=3", ".iterations=3", "slam..x=1", "=3", "a b.c=1"}) {
    try {
      parseOverride(text);
      ADD_FAILURE() << text << " was accepted";
    } catch (const PipelineError& e) {
      ASSERT_THAT(e.diagnostics(), SizeIs(1));
      const Diagnostic& d = e.diagnostics()[0];
      EXPECT_EQ(d.where.file, "--set");
      EXPECT_EQ(d.where.line, 0);
      EXPECT_EQ(d.message, std::string("malformed --set '") + text +
                               "': expected stage.param=value, stage.param.sub=value or "
                               "stage.type=TYPE");
      EXPECT_THAT(d.str(), StartsWith("--set: error: malformed --set"));
    }
  }
}

TEST(Overrides, SetParamIsAppliedAndTyped) {
  const ResolvedPipeline r = resolve(
      kPipeline, {parseOverride("slam.iterations=7"), parseOverride("slam.quantiles=[0.1, 0.9]"),
                  parseOverride("log.path=other/dir"), parseOverride("slam.filter.max=2.5")});
  const StageDecl& slam = r.doc.stages[1];
  EXPECT_EQ(slam.params["iterations"], 7);
  EXPECT_TRUE(slam.params["iterations"].is_number_integer());
  EXPECT_EQ(slam.params["quantiles"], json({0.1, 0.9}));
  EXPECT_EQ(slam.params["filter"], json::parse(R"({"min": 0.1, "max": 2.5})"));
  EXPECT_EQ(r.doc.stages[0].params["path"], "other/dir");
  EXPECT_EQ(slam.params_where.at("iterations").file, "--set");
  EXPECT_EQ(slam.params_where.at("filter.max").file, "--set");
}

TEST(Overrides, LaterFlagWins) {
  const PipelineDoc doc =
      loadPipelineText(kPipeline, "p.yaml",
                       {parseOverride("slam.iterations=7"), parseOverride("slam.iterations=9")});
  EXPECT_EQ(doc.stages[1].params["iterations"], 9);
}

TEST(Overrides, WrongTypeIsRejectedBySchema) {
  const auto d = resolveErrors(kPipeline, {parseOverride("slam.iterations=abc")});
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.file, "--set");
  EXPECT_EQ(d[0].where.line, 0);
  EXPECT_EQ(d[0].str(),
            "--set: error: --set slam.iterations=abc: expected integer, got string \"abc\"");
}

TEST(Overrides, UnknownParamIsRejected) {
  const auto d = resolveErrors(kPipeline, {parseOverride("slam.iteratons=3")});
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.file, "--set");
  EXPECT_THAT(d[0].message, StartsWith("--set slam.iteratons=3: unknown key \"iteratons\"; "
                                       "did you mean \"iterations\"?"));
}

TEST(Overrides, TypeSwap) {
  const ResolvedPipeline r = resolve(kPipeline, {parseOverride("relay.type=t.relay_alt")});
  EXPECT_EQ(r.doc.stages[2].type, "t.relay_alt");
  EXPECT_EQ(r.types[2]->spec.type, "t.relay_alt");
  EXPECT_EQ(r.doc.stages[2].type_where.file, "--set");
  EXPECT_EQ(r.doc.stages[2].params, json::parse(R"({"gain": 2})"));  // the new type's defaults
}

TEST(Overrides, TypeSwapToUnknownType) {
  const auto d = resolveErrors(kPipeline, {parseOverride("relay.type=t.rely")});
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.file, "--set");
  EXPECT_EQ(d[0].message,
            "--set relay.type=t.rely: unknown stage type 't.rely'; did you mean 't.relay'?");
}

TEST(Overrides, UnknownStage) {
  const auto d = loadErrors(kPipeline, {parseOverride("slm.iterations=3")});
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.file, "--set");
  EXPECT_EQ(d[0].where.line, 0);
  EXPECT_EQ(d[0].message, "--set slm.iterations=3: no stage 'slm' in p.yaml; did you mean 'slam'?");
}

TEST(Overrides, UnknownStageWithoutCloseIdListsIds) {
  const auto d = loadErrors(kPipeline, {parseOverride("camera.x=3")});
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].message,
            "--set camera.x=3: no stage 'camera' in p.yaml (stages: log, slam, relay, map)");
}

TEST(Overrides, EveryBadFlagIsReported) {
  const auto d = loadErrors(kPipeline, {parseOverride("slm.a=1"), parseOverride("slam.type=[x]"),
                                        parseOverride("slam.iterations.sub=1")});
  ASSERT_THAT(d, SizeIs(3));
  EXPECT_THAT(d[0].message, HasSubstr("no stage 'slm'"));
  EXPECT_EQ(d[1].message, "--set slam.type=[x]: a stage type must be text, like map.grid2d");
  EXPECT_EQ(d[2].message,
            "--set slam.iterations.sub=1: param 'iterations' of stage 'slam' is a number, not a "
            "map, so it has no 'sub'");
}

// ----------------------------------------------------------------------- DOT

TEST(Dot, OneNodePerStageOneEdgePerWire) {
  const std::string dot = toDot(resolve(kPipeline));
  EXPECT_THAT(dot, StartsWith("digraph \"demo\" {\n"));
  EXPECT_THAT(dot, HasSubstr("  \"log\" [label=\"log\\nt.scan_source\"];\n"));
  EXPECT_THAT(dot, HasSubstr("  \"log\" -> \"slam\" [label=\"odom\u2192odom (Odometry)\"];\n"));
  EXPECT_THAT(dot, HasSubstr("  \"relay\" -> \"map\" [label=\"out\u2192pose (Pose2D)\"];\n"));
  EXPECT_EQ(std::count(dot.begin(), dot.end(), '\n'), 1 + 2 + 4 + 5 + 1);
  EXPECT_EQ(dot.back(), '\n');
}

TEST(Dot, QuotesAreEscaped) {
  const std::string dot = toDot(resolve(withLine(1, R"(pipeline: 'say "hi" \ bye')")));
  EXPECT_THAT(dot, StartsWith(R"(digraph "say \"hi\" \\ bye" {)"));
}

}  // namespace
}  // namespace strata::runtime
