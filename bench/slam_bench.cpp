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
// With loop closure (the *_LoopClosure benchmarks): the front end, then slam.pose_graph on its
// poses (pipelines/intel_slam.yaml's chain), both timed; counters add the graph's optimisations
// (count, mean ms each) and closures accepted. Intel_Reoptimize times one optimisation of the
// whole Intel graph from the previous solution: the graph as it stands before the run's final
// optimisation (its last 0-50 nodes and their closures new), with the run's own Ceres settings.
// Utm30_*: the simulated paper room rendered with a Hokuyo UTM-30LX's geometry (1081 beams over
// 270 deg, 40 Hz, 30 m), front end and loop closure, read from $STRATA_UTM30_DATASET (default
// out/paper_room_utm30), rendered by
//   build/bin/strata sim scenes/paper_room.yaml out/paper_room_utm30 --set robot.laser.step_deg=0.25
//     --set robot.laser.rate_hz=40 --set robot.laser.max_range=30 --set robot.camera.rate_hz=0.5
// with ate_m, the ATE RMSE (SE(2)-aligned) of the final trajectory against the simulator's.
// Run: build/bin/slam_bench [--benchmark_filter=Intel]. Data: ../shared/data (README there).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>

#include "laser_scan_inserter_2d.h"
#include "log_odds_grid_2d.h"
#include "pose_graph_stage.h"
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
const std::vector<Delivery>& utm30() {
  static const std::vector<Delivery> d = [] {
    const char* env = std::getenv("STRATA_UTM30_DATASET");
    const std::filesystem::path dir = env ? env : "out/paper_room_utm30";
    if (!std::filesystem::exists(dir / "scan.clf")) return std::vector<Delivery>{};
    return playDriver<drivers::CarmenDriver>(
        {{"path", (dir / "scan.clf").string()}, {"laser", "robotlaser1"}}, {});
  }();
  return d;
}
const std::vector<Delivery>& intel() {
  static const std::vector<Delivery> d = std::filesystem::exists(STRATA_INTEL_BAG)
                                             ? readRosbag(STRATA_INTEL_BAG)
                                             : std::vector<Delivery>{};
  return d;
}

// A log's scan count and stamp range.
struct LogSpan {
  explicit LogSpan(const std::vector<Delivery>& log)
      : first(log.front().message->header.stamp), last(first) {
    for (const auto& d : log) {
      scans += d.port == "scan" ? 1 : 0;
      first = std::min(first, d.message->header.stamp);
      last = std::max(last, d.message->header.stamp);
    }
  }
  std::size_t scans = 0;
  Time first, last;
};

template <class StageT>
void playLog(benchmark::State& state, const std::vector<Delivery>& log,
             const nlohmann::json& params = nlohmann::json::object()) {
  if (log.empty()) {
    state.SkipWithError("log not found under ../shared/data");
    return;
  }
  const LogSpan span(log);
  const std::size_t scans = span.scans;
  const Time first = span.first, last = span.last;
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
// As pipelines/intel_slam.yaml: the defaults (the bag's stamps jitter while its order is true;
// odom_lookup auto switches to the arrival lookup at its 7th scan).
const nlohmann::json kIntelParams = nlohmann::json::object();
void Intel_Correlative(benchmark::State& s) { playLog<CorrelativeStage>(s, intel(), kIntelParams); }
void Intel_Icp(benchmark::State& s) { playLog<IcpStage>(s, intel(), kIntelParams); }

// Front end and back end over a whole log; see the header.
// ATE RMSE of `estimate` against the TUM file `truth` (stamps matched exactly), after the
// least-squares SE(2) alignment (Umeyama without scale), as `strata eval traj` computes it.
double ateRmse(const std::vector<Ptr<msg::Pose2D>>& estimate, const std::string& truth) {
  std::map<long long, Eigen::Vector2d> gt;
  std::ifstream in(truth);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    double t, x, y;
    f >> t >> x >> y;
    gt[std::llround(t * 1e3)] = {x, y};
  }
  std::vector<Eigen::Vector2d> a, b;
  for (const auto& p : estimate) {
    const auto it = gt.find(std::llround(toSeconds(p->header.stamp) * 1e3));
    if (it == gt.end()) continue;
    a.emplace_back(p->pose.x, p->pose.y);
    b.push_back(it->second);
  }
  if (a.size() < 2) return -1.0;
  Eigen::Vector2d ca = Eigen::Vector2d::Zero(), cb = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) {
    ca += a[i];
    cb += b[i];
  }
  ca /= static_cast<double>(a.size());
  cb /= static_cast<double>(b.size());
  double sxx = 0, sxy = 0;  // the rotation that best maps a - ca onto b - cb
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector2d p = a[i] - ca, q = b[i] - cb;
    sxx += p.dot(q);
    sxy += p.x() * q.y() - p.y() * q.x();
  }
  const double th = std::atan2(sxy, sxx), c = std::cos(th), s = std::sin(th);
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector2d p = a[i] - ca;
    const Eigen::Vector2d r(c * p.x() - s * p.y(), s * p.x() + c * p.y());
    sum += (r + cb - b[i]).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(a.size()));
}

template <class StageT>
void playLogWithLoopClosure(benchmark::State& state, const std::vector<Delivery>& log,
                            const nlohmann::json& params = nlohmann::json::object(),
                            const std::string* truth = nullptr) {
  if (log.empty()) {
    state.SkipWithError("log not found under ../shared/data");
    return;
  }
  const LogSpan span(log);
  const std::size_t scans = span.scans;
  const Time first = span.first, last = span.last;
  double optimizations = 0, optimization_ms = 0, accepted = 0;
  std::vector<Ptr<msg::Pose2D>> trajectory;
  for (auto _ : state) {
    auto front = strata::testing::StageRunner::of<StageT>(params);
    const auto poses = runStage(front, log);
    auto graph = strata::testing::StageRunner::of<PoseGraphStage>(nlohmann::json::object());
    trajectory = runBackEnd(graph, log, poses);
    benchmark::DoNotOptimize(trajectory.data());
    optimizations = static_cast<double>(graph.counter("optimizations"));
    optimization_ms = static_cast<double>(graph.counter("optimization_ms"));
    accepted = static_cast<double>(graph.counter("closures_accepted"));
  }
  using C = benchmark::Counter;
  state.counters["s_per_scan"] =
      C(static_cast<double>(scans), C::kIsIterationInvariantRate | C::kInvert);
  state.counters["real_time_factor"] = C(toSeconds(last - first), C::kIsIterationInvariantRate);
  state.counters["optimizations"] = optimizations;
  state.counters["ms_per_optimization"] = optimizations > 0 ? optimization_ms / optimizations : 0;
  state.counters["closures_accepted"] = accepted;
  if (truth != nullptr) state.counters["ate_m"] = ateRmse(trajectory, *truth);
}

void MitCsail_Correlative_LoopClosure(benchmark::State& s) {
  playLogWithLoopClosure<CorrelativeStage>(s, mitCsail());
}
void MitCsail_Icp_LoopClosure(benchmark::State& s) { playLogWithLoopClosure<IcpStage>(s, mitCsail()); }
void Intel_Correlative_LoopClosure(benchmark::State& s) {
  playLogWithLoopClosure<CorrelativeStage>(s, intel(), kIntelParams);
}
void Intel_Icp_LoopClosure(benchmark::State& s) {
  playLogWithLoopClosure<IcpStage>(s, intel(), kIntelParams);
}

// The simulator's ground truth beside the UTM-30LX dataset.
const std::string& utm30Truth() {
  static const std::string t = [] {
    const char* env = std::getenv("STRATA_UTM30_DATASET");
    return (std::filesystem::path(env ? env : "out/paper_room_utm30") / "trajectory.txt").string();
  }();
  return t;
}
void Utm30_Correlative_LoopClosure(benchmark::State& s) {
  playLogWithLoopClosure<CorrelativeStage>(s, utm30(), nlohmann::json::object(), &utm30Truth());
}
void Utm30_Icp_LoopClosure(benchmark::State& s) {
  playLogWithLoopClosure<IcpStage>(s, utm30(), nlohmann::json::object(), &utm30Truth());
}

// Intel's poses from slam.correlative with its defaults, or nothing (the state skipped) without
// the log.
std::optional<std::vector<Ptr<msg::Pose2D>>> intelFrontEnd(benchmark::State& state) {
  if (intel().empty()) {
    state.SkipWithError("log not found under ../shared/data");
    return std::nullopt;
  }
  auto front = strata::testing::StageRunner::of<CorrelativeStage>(kIntelParams);
  return runStage(front, intel());
}

void Intel_Reoptimize(benchmark::State& state) {
  const auto poses = intelFrontEnd(state);
  if (!poses) return;
  auto graph = strata::testing::StageRunner::of<PoseGraphStage>(nlohmann::json::object());
  feedBackEnd(graph, intel(), *poses);
  const PoseGraph2D before = graph.as<PoseGraphStage>().graph();  // not finished: not optimised
  const PoseGraphStage& stage = graph.as<PoseGraphStage>();
  PoseGraphOptimizeOptions o;
  o.max_iterations = stage.options().max_iterations;
  o.huber_scale = stage.options().optimizer.huber_scale;
  o.sequential_huber_scale = stage.options().optimizer.sequential_huber_scale;
  o.rejection_chi2 = stage.options().optimizer.rejection_chi2;
  PoseGraphOptimizeResult r;
  for (auto _ : state) {
    state.PauseTiming();
    PoseGraph2D g = before;
    state.ResumeTiming();
    r = g.optimize(o);
    benchmark::DoNotOptimize(&g);
  }
  state.counters["nodes"] = static_cast<double>(before.nodeCount());
  state.counters["edges"] = static_cast<double>(before.edges().size());
  state.counters["iterations"] = r.iterations;
}

void Intel_Grid2dUpdate(benchmark::State& state) {
  const auto front = intelFrontEnd(state);
  if (!front) return;
  const auto& poses = *front;
  std::vector<const msg::LaserScan*> scans;
  for (const auto& d : intel()) {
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
BENCHMARK(MitCsail_Correlative_LoopClosure)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(MitCsail_Icp_LoopClosure)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(Intel_Correlative_LoopClosure)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(Intel_Icp_LoopClosure)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(Intel_Reoptimize)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(Utm30_Correlative_LoopClosure)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(Utm30_Icp_LoopClosure)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
