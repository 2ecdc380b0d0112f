// slam_bench: speed of the scan matchers (slam.correlative, slam.icp) on real benchmark logs.
//
// Each iteration plays a whole log (read into memory once, outside the timing) through a
// stage, as the runtime would: odometry and scans in file order, one pose out per scan.
// Reported per log and matcher:
//   s_per_scan        wall time per scan (the whole stage: points, prediction, match, map)
//   real_time_factor  log duration / wall time (>= 50 on one core is the issue #5 bar)
// and the log-odds grid update of map.grid2d (ray casting every beam of every scan into a
// 5 cm grid that grows as the robot explores), Intel's scans at the poses slam.correlative
// gives them: s_per_scan of the grid alone.
// Run: build/bin/slam_bench [--benchmark_filter=Intel]. Data: ../shared/data (README there).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "laser_scan_inserter_2d.h"
#include "log_odds_grid_2d.h"
#include "scan_matching_stage.h"
#include "slam_test_util.h"

namespace {

using namespace strata;
using namespace strata::slam;
using namespace strata::slam::testing;

const std::vector<Delivery>& mitCsail() {
  static const std::vector<Delivery> d = std::filesystem::exists(STRATA_MIT_CSAIL_CLF)
                                             ? readCarmen(STRATA_MIT_CSAIL_CLF)
                                             : std::vector<Delivery>{};
  return d;
}
const std::vector<Delivery>& intel() {
  static const std::vector<Delivery> d = std::filesystem::exists(STRATA_INTEL_BAG)
                                             ? readRosbag(STRATA_INTEL_BAG)
                                             : std::vector<Delivery>{};
  return d;
}

template <class StageT>
void playLog(benchmark::State& state, const std::vector<Delivery>& log,
             const nlohmann::json& params = nlohmann::json::object()) {
  if (log.empty()) {
    state.SkipWithError("log not found under ../shared/data");
    return;
  }
  std::size_t scans = 0;
  Time first = log.front().message->header.stamp, last = first;
  for (const auto& d : log) {
    scans += d.port == "scan" ? 1 : 0;
    first = std::min(first, d.message->header.stamp);
    last = std::max(last, d.message->header.stamp);
  }
  for (auto _ : state) {
    auto runner = strata::testing::StageRunner::of<StageT>(params);
    const auto poses = runStage(runner, log);
    benchmark::DoNotOptimize(poses.data());
  }
  using C = benchmark::Counter;
  state.counters["s_per_scan"] =
      C(static_cast<double>(scans), C::kIsIterationInvariantRate | C::kInvert);
  state.counters["real_time_factor"] = C(toSeconds(last - first), C::kIsIterationInvariantRate);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * scans));
}

void MitCsail_Correlative(benchmark::State& s) { playLog<CorrelativeStage>(s, mitCsail()); }
void MitCsail_Icp(benchmark::State& s) { playLog<IcpStage>(s, mitCsail()); }
// As pipelines/intel_slam.yaml: the bag's stamps jitter, its order is true.
const nlohmann::json kIntelParams = {{"odom_lookup", "arrival"}};
void Intel_Correlative(benchmark::State& s) { playLog<CorrelativeStage>(s, intel(), kIntelParams); }
void Intel_Icp(benchmark::State& s) { playLog<IcpStage>(s, intel(), kIntelParams); }

void Intel_Grid2dUpdate(benchmark::State& state) {
  const auto& log = intel();
  if (log.empty()) {
    state.SkipWithError("log not found under ../shared/data");
    return;
  }
  auto runner = strata::testing::StageRunner::of<CorrelativeStage>(kIntelParams);
  const auto poses = runStage(runner, log);
  std::vector<const msg::LaserScan*> scans;
  for (const auto& d : log) {
    if (d.port == "scan") scans.push_back(static_cast<const msg::LaserScan*>(d.message.get()));
  }
  for (auto _ : state) {
    mapping::LogOddsGrid2D grid(mapping::LogOddsGrid2D::Options{});
    for (std::size_t i = 0; i < scans.size(); ++i) {
      mapping::insertScan(*scans[i], poses[i]->pose, 5.0, &grid);  // map.grid2d defaults
    }
    benchmark::DoNotOptimize(&grid);
  }
  using C = benchmark::Counter;
  state.counters["s_per_scan"] =
      C(static_cast<double>(scans.size()), C::kIsIterationInvariantRate | C::kInvert);
}

BENCHMARK(MitCsail_Correlative)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(MitCsail_Icp)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(Intel_Correlative)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(Intel_Icp)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(Intel_Grid2dUpdate)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
