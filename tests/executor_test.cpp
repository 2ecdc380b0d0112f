// Executor: event order, determinism across thread counts, failures that name
// the stage, partial outputs, stop requests, counters and the trace file. The
// pipelines are written inline and run on the test plugins (tests/plugins).
#include "executor.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline.h"
#include "plugin_registry.h"
#include "test_support.h"

namespace strata::runtime {
namespace {

namespace fs = std::filesystem;

const PluginRegistry& registry() {
  static PluginRegistry* r = [] {
    auto* reg = new PluginRegistry;
    reg->loadDirectories({STRATA_TEST_PLUGIN_DIR});
    return reg;
  }();
  return *r;
}

using strata::testing::readFile;

std::vector<std::string> lines(const std::string& text) {
  return strata::testing::splitLines(text);
}

class ExecutorTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = tmp_.path(); }

  RunResult run(const std::string& yaml, int threads, const fs::path& out,
                const std::vector<Override>& overrides = {}, std::atomic<bool>* stop = nullptr,
                const fs::path& trace = {}) {
    const auto resolved =
        resolvePipeline(loadPipelineText(yaml, "test.yaml", overrides), registry());
    RunOptions options;
    options.threads = threads;
    options.out_dir = out;
    options.stop = stop;
    options.trace_file = trace;
    options.max_events_in_flight = 8;  // small, so back-pressure is exercised
    return runPipeline(resolved, options);
  }

  strata::testing::TempDir tmp_{"strata_executor"};
  fs::path dir_;
};

constexpr const char* kChain = R"(
pipeline: chain
stages:
  - id: src
    type: test.source
    params: {count: 6, period_ms: 10}
  - id: scale
    type: test.scale
    in: {odom: src.odom}
    params: {factor: 2, offset: 1}
  - id: sink
    type: test.sink
    in: {odom: scale.odom}
    params: {path: chain.txt}
)";

TEST_F(ExecutorTest, ChainDeliversEveryMessageInOrderUnderOutDir) {
  const RunResult r = run(kChain, 1, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  EXPECT_FALSE(r.partial);
  EXPECT_EQ(r.events, 6);
  const auto got = lines(readFile(dir_ / "chain.txt"));
  ASSERT_EQ(got.size(), 6u);
  // x = i * 2 + 1; stamps 10 ms apart.
  EXPECT_EQ(got[0], "0 base_link 1.000000 1.000000 0.000000");
  EXPECT_EQ(got[3].substr(0, got[3].find(' ')), "30000000");
  EXPECT_NE(got[3].find(" 7.000000 "), std::string::npos) << got[3];
  ASSERT_EQ(r.stages.size(), 3u);
  EXPECT_EQ(r.stages[1].id, "scale");
  EXPECT_EQ(r.stages[1].received, 6);
  EXPECT_EQ(r.stages[1].emitted, 6);
  EXPECT_EQ(r.stages[2].received, 6);
}

// Two sources at different rates (with equal stamps, broken by file order),
// a merge, a fan-out into branches with different costs: the interleaving must
// be the same with any thread count.
constexpr const char* kDiamond = R"(
pipeline: diamond
stages:
  - id: slow
    type: test.source
    params: {count: 40, period_ms: 30, start_ms: 0}
  - id: fast
    type: test.source
    params: {count: 100, period_ms: 10, start_ms: 0}
  - id: left
    type: test.scale
    in: {odom: slow.odom}
    params: {factor: 3, sleep_us: 300}
  - id: right
    type: test.scale
    in: {odom: fast.odom}
    params: {factor: -1, sleep_us: 50}
  - id: merge
    type: test.merge
    in: {a: left.odom, b: right.odom}
  - id: tail
    type: test.scale
    in: {odom: merge.odom}
    params: {offset: 0.5, sleep_us: 20}
  - id: sink
    type: test.sink
    in: {odom: tail.odom}
    params: {path: merged.txt}
  - id: sink_right
    type: test.sink
    in: {odom: right.odom}
    params: {path: right.txt}
)";

TEST_F(ExecutorTest, ThreadsGiveIdenticalOutputs) {
  const RunResult one = run(kDiamond, 1, dir_ / "t1");
  ASSERT_EQ(one.exit_code, 0) << one.error;
  const std::string merged = readFile(dir_ / "t1" / "merged.txt");
  const std::string right = readFile(dir_ / "t1" / "right.txt");
  ASSERT_EQ(lines(merged).size(), 140u);
  for (int threads : {2, 4}) {
    const fs::path out = dir_ / ("t" + std::to_string(threads));
    const RunResult r = run(kDiamond, threads, out);
    ASSERT_EQ(r.exit_code, 0) << r.error;
    EXPECT_EQ(readFile(out / "merged.txt"), merged) << threads << " threads";
    EXPECT_EQ(readFile(out / "right.txt"), right) << threads << " threads";
    EXPECT_EQ(r.events, one.events);
  }
}

TEST_F(ExecutorTest, SourcesAreMergedByStampWithTiesInFileOrder) {
  const RunResult r = run(kDiamond, 1, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  const auto got = lines(readFile(dir_ / "merged.txt"));
  ASSERT_EQ(got.size(), 140u);
  long long last = -1;
  for (const auto& l : got) {
    const long long stamp = std::stoll(l.substr(0, l.find(' ')));
    EXPECT_GE(stamp, last) << l;
    last = stamp;
  }
  // At t = 0 both sources emit; "slow" comes first in the file.
  EXPECT_NE(got[0].find(" a "), std::string::npos) << got[0];
  EXPECT_NE(got[1].find(" b "), std::string::npos) << got[1];
  const auto& merge = r.stages[4];
  EXPECT_EQ(merge.id, "merge");
  EXPECT_EQ(merge.counters.at("from_b"), 100);
}

TEST_F(ExecutorTest, FailureInProcessNamesStageAndLeavesPartialOutputs) {
  for (int threads : {1, 2}) {
    const fs::path out = dir_ / std::to_string(threads);
    const RunResult r = run(kChain, threads, out, {parseOverride("scale.fail_at=3")});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(r.partial);
    EXPECT_NE(r.error.find("stage 'scale' (test.scale)"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("injected failure"), std::string::npos) << r.error;
    // The sink still finished: it wrote what it had (messages 0, 1, 2), marked partial.
    const auto got = lines(readFile(out / "chain.txt"));
    ASSERT_EQ(got.size(), 4u) << threads << " threads";
    EXPECT_EQ(got[0], "# partial");
  }
}

// Issue 16 (fault injection): a stage that emits a message whose type is not its port's (an
// Odometry subclass whose type name says Pose2D, as a plugin built against other headers would
// hand over) is stopped at that emit, named, exit 1; the message reaches no one and the sink
// finishes with what came before, marked partial.
TEST_F(ExecutorTest, AMessageOfTheWrongTypeOnAPortStopsTheStageNamed) {
  for (int threads : {1, 2}) {
    const fs::path out = dir_ / std::to_string(threads);
    const RunResult r = run(kChain, threads, out, {parseOverride("scale.impostor_at=3")});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(r.partial);
    EXPECT_NE(r.error.find("stage 'scale' (test.scale)"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("emitted a Pose2D on output port 'odom', declared Odometry"),
              std::string::npos)
        << r.error;
    const auto got = lines(readFile(out / "chain.txt"));
    ASSERT_EQ(got.size(), 4u) << threads << " threads";
    EXPECT_EQ(got[0], "# partial");
  }
}

// A throw in finish(): the stage is named with the phase, exit 1; every message reached the
// sink before, and the sink still finishes, marked partial.
TEST_F(ExecutorTest, AThrowInFinishNamesTheStageAndTheRestStillFinish) {
  for (int threads : {1, 2}) {
    const fs::path out = dir_ / std::to_string(threads);
    const RunResult r = run(kChain, threads, out, {parseOverride("scale.fail_in_finish=true")});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(r.partial);
    EXPECT_NE(r.error.find("stage 'scale' (test.scale) failed in finish"), std::string::npos)
        << r.error;
    EXPECT_NE(r.error.find("injected failure in finish()"), std::string::npos) << r.error;
    const auto got = lines(readFile(out / "chain.txt"));
    ASSERT_EQ(got.size(), 7u) << threads << " threads";  // "# partial" and all 6
    EXPECT_EQ(got[0], "# partial");
  }
}

TEST_F(ExecutorTest, FailureInSourceStopsReadingAndFinishesTheRest) {
  const RunResult r = run(kChain, 1, dir_, {parseOverride("src.fail_at=4")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.error.find("stage 'src' (test.source)"), std::string::npos) << r.error;
  const auto got = lines(readFile(dir_ / "chain.txt"));
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(got[0], "# partial");
}

TEST_F(ExecutorTest, ANonStandardExceptionFromAConstructorIsExitOneNamingTheStage) {
  const std::string yaml = std::string(kChain) + R"(
  - id: bad
    type: test.throwing_constructor
    in: {odom: src.odom}
)";
  const RunResult r = run(yaml, 1, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.error.find("stage 'bad' (test.throwing_constructor) failed in create: unknown "
                         "exception"),
            std::string::npos)
      << r.error;
  EXPECT_EQ(r.events, 0);
  EXPECT_FALSE(fs::exists(dir_ / "chain.txt"));
}

TEST_F(ExecutorTest, InputErrorInConfigureIsExitTwoAndRunsNothing) {
  const std::string yaml = std::string(kChain) + R"(
  - id: bad
    type: test.throwing_configure
    in: {odom: src.odom}
)";
  const RunResult r = run(yaml, 1, dir_);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.error.find("stage 'bad' (test.throwing_configure)"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("configure"), std::string::npos) << r.error;
  EXPECT_EQ(r.events, 0);
  EXPECT_FALSE(fs::exists(dir_ / "chain.txt"));
}

TEST_F(ExecutorTest, StopRequestStillFinishesEveryStage) {
  std::atomic<bool> stop{true};
  const RunResult r = run(kChain, 2, dir_, {}, &stop);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(r.partial);
  EXPECT_EQ(r.events, 0);
  EXPECT_EQ(readFile(dir_ / "chain.txt"), "# partial\n");
}

TEST_F(ExecutorTest, AbsoluteOutputPathIgnoresOutDir) {
  const fs::path abs = dir_ / "elsewhere" / "abs.txt";
  const RunResult r =
      run(kChain, 1, dir_ / "out", {parseOverride("sink.path=" + abs.string())});
  ASSERT_EQ(r.exit_code, 0) << r.error;
  EXPECT_EQ(lines(readFile(abs)).size(), 6u);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "chain.txt"));
}

TEST_F(ExecutorTest, TraceIsChromeTraceEventJson) {
  const fs::path trace = dir_ / "trace.json";
  const RunResult r = run(kDiamond, 2, dir_, {}, nullptr, trace);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  const auto doc = nlohmann::json::parse(readFile(trace));
  ASSERT_TRUE(doc.contains("traceEvents"));
  int process_left = 0, finish = 0, threads_named = 0;
  for (const auto& ev : doc["traceEvents"]) {
    ASSERT_TRUE(ev.contains("ph"));
    if (ev["ph"] == "M" && ev["name"] == "thread_name") ++threads_named;
    if (ev["ph"] != "X") continue;
    EXPECT_GE(ev["dur"].get<double>(), 0.0);
    if (ev["name"] == "left" && ev["cat"] == "process") ++process_left;
    if (ev["cat"] == "finish") ++finish;
  }
  EXPECT_EQ(process_left, 40);  // one per event that reached it
  EXPECT_EQ(finish, 8);         // every stage
  EXPECT_EQ(threads_named, 3);  // main + 2 workers
}

}  // namespace
}  // namespace strata::runtime
