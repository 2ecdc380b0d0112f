// slam.pose_graph end to end under StageRunner, behind slam.correlative: a simulated drive of
// two laps around the room's open middle with drifting odometry (the loop it closes), scans that
// see nothing, jittered scan stamps, a mis-wired pose stream, refused params and the
// constraints file.
#include "pose_graph_stage.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "slam_test_util.h"

namespace strata::slam {
namespace {

namespace fs = std::filesystem;
using namespace strata::slam::testing;
using strata::testing::StageRunner;

// A drive: scans from the true poses, each followed by its odometry, which over-reads distance
// by 5 % and turns 3 % too far (as scan_matching_stage_test's drive()).
struct Drive {
  std::vector<Delivery> deliveries;  // scan, odom, scan, odom, ...
  std::vector<Pose2d> truth;         // per scan
  std::vector<Time> stamps;          // per scan
};

// `laps` laps, counter-clockwise, of a rounded rectangle in the room's open middle band: along
// y = -1.0 from x = -3.0 to 2.6, up at x ~ 2.92, back along y ~ 0.44, down at x ~ -3.32. It
// keeps > 0.5 m from the inner wall (y = 1.0), the pillar (y <= -1.6) and the boxes. Straight
// steps of 0.1 m; each corner is 10 steps of 0.05 m and pi/20. 168 scans a lap (15.7 m).
// Scans of 181 beams over 2 pi / 3, 1 cm noise: the front end drifts (3.5 to 4.5 cm over two
// laps). Over pi it hardly does in this room (about 2 cm, and no worse on the second lap than
// on the first), less than the closures' own error, and the graph can only add to it.
Drive loopDrive(int laps) {
  const auto world = roomWorld();
  std::vector<Pose2d> steps;
  const Pose2d straight{0.1, 0.0, 0.0}, turn{0.05, 0.0, M_PI / 20};
  for (int lap = 0; lap < laps; ++lap) {
    for (int side : {56, 8, 56, 8}) {
      steps.insert(steps.end(), static_cast<std::size_t>(side), straight);
      steps.insert(steps.end(), 10, turn);
    }
  }
  Drive d;
  Pose2d truth{-3.0, -1.0, 0.0}, odom = truth;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Time stamp = (1000 + static_cast<Time>(i)) * kNanosPerSecond / 5;
    auto scan = std::make_shared<msg::LaserScan>(
        castScan(world, truth, 181, 2 * M_PI / 3, 30.0, 0.01, static_cast<unsigned>(i + 1)));
    scan->header.stamp = stamp;
    d.deliveries.push_back({"scan", scan});
    auto o = std::make_shared<msg::Odometry>();
    o->header.stamp = stamp;
    o->pose = odom;
    d.deliveries.push_back({"odom", o});
    d.truth.push_back(truth);
    d.stamps.push_back(stamp);
    const Pose2d& s = steps[i];
    truth = truth * s;
    odom = odom * Pose2d{s.x * 1.05, s.y, s.theta * 1.03};
  }
  return d;
}

msg::LaserScan& scanOf(Drive& d, std::size_t i) {
  auto copy = std::make_shared<msg::LaserScan>(
      *std::static_pointer_cast<const msg::LaserScan>(d.deliveries[2 * i].message));
  d.deliveries[2 * i].message = copy;
  return *copy;
}

// Worst position error against the truth; both start at the same pose (the map frame is the
// first odometry pose), so no alignment.
double maxError(const std::vector<Ptr<msg::Pose2D>>& poses, const std::vector<Pose2d>& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < poses.size() && i < truth.size(); ++i) {
    worst =
        std::max(worst, std::hypot(poses[i]->pose.x - truth[i].x, poses[i]->pose.y - truth[i].y));
  }
  return worst;
}

// The front end (slam.correlative, defaults) and the graph (slam.pose_graph, `graph_params`)
// behind it.
struct GraphRun {
  std::vector<Ptr<msg::Pose2D>> frontend;
  std::vector<Ptr<msg::Pose2D>> trajectory;  // the graph's final one, as poses
  StageRunner front;
  StageRunner graph;
};

GraphRun runBoth(const Drive& d, nlohmann::json graph_params = nlohmann::json::object(),
            StageRunner::Options graph_options = {}) {
  GraphRun r{{}, {}, StageRunner::of<CorrelativeStage>(), StageRunner::of<PoseGraphStage>(
                                                         std::move(graph_params),
                                                         std::move(graph_options))};
  r.frontend = runStage(r.front, d.deliveries);
  r.trajectory = runBackEnd(r.graph, d.deliveries, r.frontend);
  return r;
}

// Every scan's pose, in scan order, stamped with the scan's stamp, on both of the graph's
// outputs.
void expectOnePosePerScan(const GraphRun& r, const Drive& d) {
  const auto trajectories = r.graph.outputs(PoseGraphStage::kTrajectory);
  ASSERT_FALSE(trajectories.empty());
  EXPECT_EQ(trajectories.back()->revision, trajectories.size());
  EXPECT_EQ(trajectories.back()->header.frame_id, "map");
  ASSERT_EQ(trajectories.back()->nodes.size(), d.stamps.size());
  for (std::size_t i = 0; i < d.stamps.size(); ++i) {
    EXPECT_EQ(trajectories.back()->nodes[i].stamp, d.stamps[i]) << "node " << i;
  }
  const auto poses = r.graph.outputs(PoseGraphStage::kPoseOut);
  ASSERT_EQ(poses.size(), d.stamps.size());
  for (std::size_t i = 0; i < d.stamps.size(); ++i) {
    EXPECT_EQ(poses[i]->header.stamp, d.stamps[i]) << "pose " << i;
    EXPECT_EQ(poses[i]->header.frame_id, "map");
  }
}

// The two-lap drive, shared by the tests that do not change it.
const Drive& twoLaps() {
  static const Drive d = loopDrive(2);
  return d;
}

TEST(PoseGraphStage, ClosesTheLoopOfADriftingDrive) {
  const Drive& d = twoLaps();
  ASSERT_EQ(d.truth.size(), 336u);
  GraphRun r = runBoth(d);
  ASSERT_EQ(r.frontend.size(), d.truth.size());
  expectOnePosePerScan(r, d);
  const double front = maxError(r.frontend, d.truth);
  const double graph = maxError(r.trajectory, d.truth);
  std::printf("two laps: worst position error %.4f m with loop closure, %.4f m front end alone; "
              "closures %lld candidates, %lld accepted, %lld rejected (score %lld, verification "
              "%lld, optimisation %lld); %lld optimisations\n",
              graph, front, static_cast<long long>(r.graph.counter("closure_candidates")),
              static_cast<long long>(r.graph.counter("closures_accepted")),
              static_cast<long long>(r.graph.counter("closures_rejected_score") +
                                     r.graph.counter("closures_rejected_verification") +
                                     r.graph.counter("closures_rejected_optimization")),
              static_cast<long long>(r.graph.counter("closures_rejected_score")),
              static_cast<long long>(r.graph.counter("closures_rejected_verification")),
              static_cast<long long>(r.graph.counter("closures_rejected_optimization")),
              static_cast<long long>(r.graph.counter("optimizations")));
  EXPECT_GT(r.graph.counter("closures_accepted"), 0);
  EXPECT_GE(r.graph.counter("closure_candidates"), r.graph.counter("closures_accepted"));
  EXPECT_GE(r.graph.counter("optimizations"), 1);
  EXPECT_EQ(r.graph.counter("scans"), 336);
  EXPECT_EQ(r.graph.counter("pairs_mismatched"), 0);
  EXPECT_LT(graph, front);
  EXPECT_LT(graph, 0.03);
}

// Closures are sought per metre of path (closure_spacing), not per node: twice the spacing
// halves the searches (candidates), and both still close the loop.
TEST(PoseGraphStage, ClosuresAreSoughtPerMetreOfPath) {
  const Drive& d = twoLaps();
  StageRunner front = StageRunner::of<CorrelativeStage>();
  const auto frontend = runStage(front, d.deliveries);
  const double front_error = maxError(frontend, d.truth);
  std::map<double, std::int64_t> candidates;
  for (const double spacing : {0.6, 1.2}) {
    StageRunner graph = StageRunner::of<PoseGraphStage>({{"closure_spacing", spacing}});
    const auto trajectory = runBackEnd(graph, d.deliveries, frontend);
    candidates[spacing] = graph.counter("closure_candidates");
    const double error = maxError(trajectory, d.truth);
    std::printf(
        "closure_spacing %.1f m: %lld candidates, %lld accepted, worst error %.4f m "
        "(front end %.4f m)\n",
        spacing, static_cast<long long>(candidates[spacing]),
        static_cast<long long>(graph.counter("closures_accepted")), error, front_error);
    EXPECT_GT(graph.counter("closures_accepted"), 0) << spacing;
    EXPECT_LT(error, front_error) << spacing;
  }
  const double ratio = static_cast<double>(candidates[1.2]) / static_cast<double>(candidates[0.6]);
  EXPECT_GT(ratio, 0.35);
  EXPECT_LT(ratio, 0.65);
}

TEST(PoseGraphStage, AScanWithEveryBeamInvalidRunsToTheEnd) {
  Drive d = loopDrive(2);
  // Scans 100..104 (on the first lap's far straight) have every beam NaN; scan 250 sees
  // nothing within range (every beam a max-range miss).
  for (std::size_t i = 100; i < 105; ++i) {
    auto& s = scanOf(d, i);
    std::fill(s.ranges.begin(), s.ranges.end(), std::numeric_limits<float>::quiet_NaN());
  }
  auto& blind = scanOf(d, 250);
  std::fill(blind.ranges.begin(), blind.ranges.end(), blind.range_max);
  GraphRun r = runBoth(d);
  ASSERT_EQ(r.frontend.size(), d.truth.size());
  expectOnePosePerScan(r, d);
  EXPECT_EQ(r.front.counter("scans_too_few_points"), 6);
  EXPECT_EQ(r.graph.counter("scans"), 336);
  for (const auto& p : r.trajectory) {
    EXPECT_TRUE(std::isfinite(p->pose.x) && std::isfinite(p->pose.y) &&
                std::isfinite(p->pose.theta));
  }
  const double graph = maxError(r.trajectory, d.truth);
  std::printf("blind scans: worst position error %.4f m with loop closure, %.4f m front end "
              "alone; %lld closures accepted\n",
              graph, maxError(r.frontend, d.truth),
              static_cast<long long>(r.graph.counter("closures_accepted")));
  EXPECT_LT(graph, 0.05);
}

TEST(PoseGraphStage, StampsOutOfOrderKeepTheScanOrder) {
  Drive d = loopDrive(2);
  // Every 7th scan's stamp goes back by 0.05 .. 0.3 s (as Intel's jitter): those by more than
  // 0.2 s fall before the previous scan's; the odometry keeps its stamps. (The front end's
  // odom_lookup auto reads the jitter from the log and switches to arrival.)
  int out_of_order = 0;
  for (std::size_t i = 3; i < d.stamps.size(); i += 7) {
    const Time shift = static_cast<Time>(1 + (i * 7919) % 6) * kNanosPerSecond / 20;
    scanOf(d, i).header.stamp -= shift;
    d.stamps[i] -= shift;
    if (d.stamps[i] < d.stamps[i - 1]) ++out_of_order;
  }
  ASSERT_GT(out_of_order, 5);
  // Delivered as in Intel's bag: each scan's odometry just before it.
  for (std::size_t i = 0; i + 1 < d.deliveries.size(); i += 2) {
    std::swap(d.deliveries[i], d.deliveries[i + 1]);
  }
  GraphRun r = runBoth(d);
  ASSERT_EQ(r.frontend.size(), d.truth.size());
  expectOnePosePerScan(r, d);
  EXPECT_EQ(r.graph.counter("pairs_mismatched"), 0);
  EXPECT_EQ(r.graph.counter("scans"), 336);
  const double graph = maxError(r.trajectory, d.truth);
  std::printf("jittered stamps (%d out of order): worst position error %.4f m with loop "
              "closure, %.4f m front end alone; %lld closures accepted; front end: "
              "odom_lookup_switched %lld\n",
              out_of_order, graph, maxError(r.frontend, d.truth),
              static_cast<long long>(r.graph.counter("closures_accepted")),
              static_cast<long long>(r.front.counter("odom_lookup_switched")));
  EXPECT_GT(r.graph.counter("closures_accepted"), 0);
  EXPECT_LT(graph, 0.05);
}

// The log reordered on the way (each message held up to 0.5 s): the front end puts it back in
// stamp order, so its poses no longer come in the scans' arrival order; each pose finds the scan
// of its stamp, none is skipped, and the loop still closes.
TEST(PoseGraphStage, PosesInStampOrderFindTheirScansInAShuffledLog) {
  const Drive& d = twoLaps();
  Drive shuffled = d;
  shuffled.deliveries = shuffledWithin(d.deliveries, kNanosPerSecond / 2);
  GraphRun r = runBoth(shuffled);
  ASSERT_EQ(r.frontend.size(), d.truth.size());
  EXPECT_GT(r.front.counter("messages_reordered"), 100);
  // Scan arrival order and pose order differ.
  std::vector<Time> arrival;
  for (const auto& x : shuffled.deliveries) {
    if (x.port == "scan") arrival.push_back(x.message->header.stamp);
  }
  std::size_t differ = 0;
  for (std::size_t i = 0; i < arrival.size(); ++i)
    differ += arrival[i] != r.frontend[i]->header.stamp;
  EXPECT_GT(differ, 50u);
  EXPECT_EQ(r.graph.counter("pairs_mismatched"), 0);
  EXPECT_EQ(r.graph.counter("scans"), 336);
  EXPECT_EQ(r.graph.log().find("without a pose"), std::string::npos) << r.graph.log();
  // Every scan's pose, each at its own stamp.
  std::map<Time, Pose2d> truth;
  for (std::size_t i = 0; i < d.stamps.size(); ++i) truth[d.stamps[i]] = d.truth[i];
  ASSERT_EQ(r.trajectory.size(), d.stamps.size());
  double worst = 0.0;
  for (const auto& p : r.trajectory) {
    ASSERT_EQ(truth.count(p->header.stamp), 1u);
    const Pose2d& t = truth[p->header.stamp];
    worst = std::max(worst, std::hypot(p->pose.x - t.x, p->pose.y - t.y));
  }
  std::printf(
      "shuffled within 0.5 s: %zu of %zu poses out of the scans' arrival order; worst "
      "%.4f m with loop closure\n",
      differ, arrival.size(), worst);
  EXPECT_GT(r.graph.counter("closures_accepted"), 0);
  EXPECT_LT(worst, 0.05);
}

// Every 5th odometry reading stamped 0.25 s early (scans 0.2 s apart; Intel's go back by up to
// 0.26 s) while the order is true, taken in stamp order (odom_lookup stamp): in that order the
// odometry steps back along its path, and the front end stops smoothing it (odom_smoothing
// re-times readings that come in their true order). The clean log is smoothed to the end.
TEST(PoseGraphStage, OdometrySmoothingStopsWhereStampOrderStepsBack) {
  const Drive& d = twoLaps();
  Drive jittered = d;
  std::size_t n = 0;
  for (auto& x : jittered.deliveries) {
    if (x.port != "odom" || ++n % 5 != 0) continue;
    auto o =
        std::make_shared<msg::Odometry>(*std::static_pointer_cast<const msg::Odometry>(x.message));
    o->header.stamp -= kNanosPerSecond / 4;
    x.message = o;
  }
  const nlohmann::json stamp = {{"odom_lookup", "stamp"}};
  auto front = StageRunner::of<CorrelativeStage>(stamp);
  const auto poses = runStage(front, jittered.deliveries);
  ASSERT_EQ(poses.size(), d.truth.size());
  EXPECT_NE(front.log().find("odom_smoothing stops here"), std::string::npos) << front.log();
  auto graph = StageRunner::of<PoseGraphStage>();
  const double worst = maxError(runBackEnd(graph, jittered.deliveries, poses), d.truth);
  auto clean = StageRunner::of<CorrelativeStage>(stamp);
  ASSERT_EQ(runStage(clean, d.deliveries).size(), d.truth.size());
  EXPECT_EQ(clean.log().find("odom_smoothing stops"), std::string::npos) << clean.log();
  // Stopped after its first 100 steps, smoothing leaves the front end within 1 cm of one that
  // never smoothed (odom_smoothing 0).
  auto plain = StageRunner::of<CorrelativeStage>(
      nlohmann::json{{"odom_lookup", "stamp"}, {"odom_smoothing", 0.0}});
  const auto plain_poses = runStage(plain, jittered.deliveries);
  std::printf(
      "every 5th odometry stamp 0.25 s early: worst %.4f m front end (%.4f m never "
      "smoothed), %.4f m with loop closure\n",
      maxError(poses, d.truth), maxError(plain_poses, d.truth), worst);
  EXPECT_LT(maxError(poses, d.truth), maxError(plain_poses, d.truth) + 0.01);
  EXPECT_LT(worst, 0.07);
}

TEST(PoseGraphStage, AMisWiredPoseStreamIsCountedAndSkipped) {
  const Drive& d = twoLaps();
  // 40 scans; the poses of scans 10..19 are stamped 1 ms late (another front end's, say).
  std::vector<Delivery> scans(d.deliveries.begin(), d.deliveries.begin() + 80);
  auto front = StageRunner::of<CorrelativeStage>();
  std::vector<Ptr<msg::Pose2D>> poses = runStage(front, scans);
  ASSERT_EQ(poses.size(), 40u);
  for (std::size_t i = 10; i < 20; ++i) {
    auto p = std::make_shared<msg::Pose2D>(*poses[i]);
    p->header.stamp += kNanosPerSecond / 1000;
    poses[i] = p;
  }
  auto graph = StageRunner::of<PoseGraphStage>();
  const auto trajectory = runBackEnd(graph, scans, poses);
  EXPECT_EQ(graph.counter("pairs_mismatched"), 10);
  EXPECT_EQ(graph.counter("scans"), 30);
  EXPECT_NE(graph.log().find("pair skipped"), std::string::npos) << graph.log();
  // The skipped pairs have no pose; the others keep theirs, in order.
  ASSERT_EQ(trajectory.size(), 30u);
  const auto out = graph.outputs(PoseGraphStage::kPoseOut);
  ASSERT_EQ(out.size(), 30u);
  for (std::size_t i = 0; i < 30; ++i) {
    const std::size_t scan = i < 10 ? i : i + 10;
    EXPECT_EQ(trajectory[i]->header.stamp, d.stamps[scan]);
    EXPECT_EQ(out[i]->header.stamp, d.stamps[scan]);
  }
  EXPECT_LT(maxError(out, {d.truth.begin(), d.truth.begin() + 10}), 0.03);

  // Every pair mis-wired: nothing reaches the graph, and finish() still ends cleanly.
  std::vector<Ptr<msg::Pose2D>> late;
  for (const auto& p : poses) {
    auto q = std::make_shared<msg::Pose2D>(*p);
    q->header.stamp = d.stamps[late.size()] + kNanosPerSecond / 1000;
    late.push_back(q);
  }
  auto none = StageRunner::of<PoseGraphStage>();
  const auto empty = runBackEnd(none, scans, late);
  EXPECT_EQ(none.counter("pairs_mismatched"), 40);
  EXPECT_EQ(none.counter("scans"), 0);
  EXPECT_TRUE(empty.empty());
  EXPECT_EQ(none.count(std::string(PoseGraphStage::kPoseOut.name)), 0u);
  EXPECT_EQ(none.as<PoseGraphStage>().graph().nodeCount(), 0u);
}

TEST(PoseGraphStage, ConfigureRejectsWhatTheSchemaCannot) {
  const std::pair<nlohmann::json, std::string> refused[] = {
      {{{"min_range", 5.0}, {"max_range", 4.0}}, "min_range"},
      {{{"min_range", 4.0}, {"max_range", 4.0}}, "min_range"},
      {{{"sequential_sigma_xy", {0.0, 0.02}}}, "sequential_sigma_xy"},
      {{{"sequential_sigma_theta", {0.0, 0.02}}}, "sequential_sigma_theta"},
      {{{"drift_sigma_xy", {0.0, 0.03}}}, "drift_sigma_xy"},
      {{{"drift_sigma_theta", {0.0, 0.003}}}, "drift_sigma_theta"},
  };
  for (const auto& [params, name] : refused) {
    try {
      StageRunner::of<PoseGraphStage>(params);
      ADD_FAILURE() << "accepted " << params.dump();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos)
          << params.dump() << ": " << e.what();
    }
  }
  // The bases must be > 0; the per-unit terms may be 0.
  EXPECT_NO_THROW(StageRunner::of<PoseGraphStage>(
      {{"sequential_sigma_xy", {0.01, 0.0}}, {"drift_sigma_theta", {0.05, 0.0}}}));
}

TEST(PoseGraphStage, WritesItsConstraintsFile) {
  const fs::path dir = fs::temp_directory_path() /
                       ("pose_graph_stage_test_" + std::to_string(::getpid()) + "_" +
                        std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  fs::create_directories(dir);
  {
    StageRunner::Options options;
    options.out_dir = dir;
    const Drive& d = twoLaps();
    GraphRun r = runBoth(d, {{"constraints", "graph/constraints.txt"}}, options);
    const fs::path file = dir / "graph" / "constraints.txt";
    ASSERT_TRUE(fs::exists(file)) << file;
    const PoseGraph2D& g = r.graph.as<PoseGraphStage>().graph();
    std::ifstream in(file);
    std::string line;
    std::size_t sequential = 0, loop = 0, inactive = 0, nodes = 0, comments = 0;
    while (std::getline(in, line)) {
      std::istringstream s(line);
      std::string tag, kind;
      s >> tag;
      if (tag == "#") {
        ++comments;
      } else if (tag == "edge") {
        int a = -1, b = -1;
        s >> kind >> a >> b;
        if (kind == "sequential") {
          // Consecutive nodes, in order.
          EXPECT_EQ(a, static_cast<int>(sequential)) << line;
          EXPECT_EQ(b, a + 1) << line;
          ++sequential;
        } else {
          EXPECT_EQ(kind, "loop") << line;
          EXPECT_LT(a, b) << line;
          ++loop;
          std::string last;
          for (std::string field; s >> field;) last = field;
          if (last == "0") ++inactive;
        }
      } else if (tag == "node") {
        std::size_t i = 0;
        double stamp = 0;
        s >> i >> stamp;
        EXPECT_EQ(i, nodes) << line;
        ++nodes;
      } else {
        ADD_FAILURE() << "unexpected line: " << line;
      }
    }
    std::printf("constraints: %zu nodes, %zu sequential edges, %zu loop edges (%zu inactive)\n",
                nodes, sequential, loop, inactive);
    EXPECT_EQ(comments, 1u);
    EXPECT_GT(nodes, 50u);
    EXPECT_EQ(nodes, g.nodeCount());
    EXPECT_EQ(sequential + 1, g.nodeCount());
    EXPECT_EQ(static_cast<std::int64_t>(loop), r.graph.counter("closures_accepted"));
    EXPECT_GT(loop, 0u);
    // A closure the optimisation dropped stays in the file, marked inactive; the counter is net
    // of those it re-admitted.
    EXPECT_LE(static_cast<std::int64_t>(inactive),
              r.graph.counter("closures_rejected_optimization"));
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  EXPECT_FALSE(fs::exists(dir));
}

}  // namespace
}  // namespace strata::slam
