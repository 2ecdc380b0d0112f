// Executor overhead: how many messages per second the runtime moves through a
// chain of stages that do no work, and how pipelining with --threads pays off
// when every stage does some work. Stages are linked in (addBuiltin), so the
// figures are the runtime's own cost, not a plugin's.
//
//   build/bin/executor_bench
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>

#include "executor.h"
#include "pipeline.h"
#include "plugin_registry.h"
#include "strata/messages.h"
#include "strata/plugin.h"

namespace {

using strata::Input;
using strata::StageContext;
using strata::StageSpec;
using strata::msg::Odometry;

std::int64_t g_count = 0;
int g_work_us = 0;

void spin(int us) {
  if (us <= 0) return;
  const auto end = std::chrono::steady_clock::now() + std::chrono::microseconds(us);
  while (std::chrono::steady_clock::now() < end) {
  }
}

class BenchSource : public strata::Source {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "bench.source";
    s.outputs = {{"odom", Odometry::kTypeName, true, ""}};
    return s;
  }
  void configure(StageContext& ctx) override { out_ = ctx.output<Odometry>("odom"); }
  bool produce() override {
    if (i_ >= g_count) return false;
    auto m = std::make_shared<Odometry>();
    m->header.stamp = i_ * 1000000;
    m->pose.x = static_cast<double>(i_++);
    out_.emit(std::move(m));
    return true;
  }

 private:
  std::int64_t i_ = 0;
  strata::OutputPort<Odometry> out_;
};

class BenchPass : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "bench.pass";
    s.inputs = {{"odom", Odometry::kTypeName, true, ""}};
    s.outputs = {{"odom", Odometry::kTypeName, true, ""}};
    return s;
  }
  void configure(StageContext& ctx) override {
    in_ = ctx.input<Odometry>("odom");
    out_ = ctx.output<Odometry>("odom");
  }
  void process(const Input& input) override {
    spin(g_work_us);
    out_.emit(input.get(in_));
  }

 private:
  strata::InputPort<Odometry> in_;
  strata::OutputPort<Odometry> out_;
};

class BenchSink : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "bench.sink";
    s.inputs = {{"odom", Odometry::kTypeName, true, ""}};
    return s;
  }
  void process(const Input& input) override { ++seen; }
  std::int64_t seen = 0;
};

const strata::runtime::PluginRegistry& registry() {
  static strata::runtime::PluginRegistry* r = [] {
    auto* reg = new strata::runtime::PluginRegistry;
    using Factories = strata::detail::StageFactories<BenchSource, BenchPass, BenchSink>;
    static const StrataPluginDescriptor d{strata::kPluginAbiVersion, "bench", "0",
                                          Factories::kList, 3};
    reg->addBuiltin(d);
    return reg;
  }();
  return *r;
}

std::string chain(int stages) {
  std::string y = "pipeline: bench\nstages:\n  - {id: s0, type: bench.source}\n";
  for (int i = 1; i <= stages; ++i) {
    y += "  - {id: s" + std::to_string(i) + ", type: bench.pass, in: {odom: s" +
         std::to_string(i - 1) + ".odom}}\n";
  }
  y += "  - {id: sink, type: bench.sink, in: {odom: s" + std::to_string(stages) + ".odom}}\n";
  return y;
}

// args: stages in the chain, threads, microseconds of work per stage and message.
void BM_Chain(benchmark::State& state) {
  const int stages = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  g_work_us = static_cast<int>(state.range(2));
  g_count = g_work_us > 0 ? 2000 : 100000;
  const auto resolved = strata::runtime::resolvePipeline(
      strata::runtime::loadPipelineText(chain(stages), "bench.yaml"), registry());
  strata::runtime::RunOptions options;
  options.threads = threads;
  for (auto _ : state) {
    const auto result = strata::runtime::runPipeline(resolved, options);
    if (result.exit_code != 0) state.SkipWithError(result.error.c_str());
  }
  // Items: message hops (one per message per stage it passes).
  state.SetItemsProcessed(state.iterations() * g_count * (stages + 1));
  state.counters["messages"] = static_cast<double>(g_count);
}
BENCHMARK(BM_Chain)
    ->ArgNames({"stages", "threads", "work_us"})
    ->Args({4, 1, 0})
    ->Args({4, 2, 0})
    ->Args({4, 1, 50})
    ->Args({4, 2, 50})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
