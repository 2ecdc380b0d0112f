// The perturbed-log battery of issue #24, its cheap cases: MIT CSAIL (1,988 scans) perturbed by
// perturb.laser_odom (the stage the sweep uses, plugins/perturb), each front end with
// slam.pose_graph behind it, scored with the relations metric against the unperturbed log's
// relations (where a scan was dropped, its pose is interpolated between the two around it). A case
// passes within 1.5x of the clean run's error, or within 0.05 m where 1.5x is smaller (today: 0.05
// m for both front ends). The whole battery, Intel included, is `strata sweep
// sweeps/slam_battery.yaml` (README); Intel at one scan in eight is here too, as the sparsest case.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "laser_odom_perturb.h"
#include "pose_graph_stage.h"
#include "scan_matching_stage.h"
#include "slam_test_util.h"

namespace strata::slam {
namespace {

using namespace strata::slam::testing;
using strata::testing::StageRunner;

// The log through perturb.laser_odom, in the order it emits (shuffle_window: held and
// released out of order).
std::vector<Delivery> perturbed(const std::vector<Delivery>& log, const nlohmann::json& params) {
  using perturb::LaserOdomPerturb;
  auto r = StageRunner::of<LaserOdomPerturb>(params);
  for (const auto& d : log) {
    if (d.port == "scan") {
      r.push(LaserOdomPerturb::kScan, std::static_pointer_cast<const msg::LaserScan>(d.message));
    } else {
      r.push(LaserOdomPerturb::kOdom, std::static_pointer_cast<const msg::Odometry>(d.message));
    }
  }
  r.finish();
  std::vector<Delivery> out;
  for (const auto& e : r.emitted()) out.push_back({e.port, e.message});
  return out;
}

struct Outcome {
  double error = 0.0;  // relations, mean translation (m)
  std::int64_t rejected = 0, resets = 0;
  std::vector<formats::StampedPose> trajectory;  // the final one, sorted by stamp
};

// A pose left out with its scan is interpolated between the two around it (up to 3 s apart: one
// scan in eight on MIT CSAIL is 1.7 s), as the battery sweep scores it.
constexpr Time kInterpolateGap = 3 * kNanosPerSecond;

template <class StageT>
Outcome run(const char* name, const std::vector<Delivery>& log, const std::string& relations,
            nlohmann::json params = nlohmann::json::object()) {
  auto front = StageRunner::of<StageT>(std::move(params));
  auto graph = StageRunner::of<PoseGraphStage>(nlohmann::json::object());
  const auto poses = runStage(front, log);
  const auto trajectory = runBackEnd(graph, log, poses);
  Outcome o;
  o.trajectory = trajectoryOf(trajectory);
  std::stable_sort(o.trajectory.begin(), o.trajectory.end(),
                   [](const auto& a, const auto& b) { return a.stamp < b.stamp; });
  const RelationsScore e = scoreRelations(o.trajectory, relations, kInterpolateGap);
  o.error = e.all.trans_mean;
  o.rejected = front.counter("matches_rejected");
  o.resets = front.counter("local_map_resets");
  std::printf(
      "%s: %.4f m over %zu relations (%zu left out); rejected %lld, restarts %lld, "
      "checked %lld (odometry %lld, velocity %lld, previous %lld), relocalised %lld\n",
      name, o.error, e.all.matched, e.all.unmatched, static_cast<long long>(o.rejected),
      static_cast<long long>(o.resets),
      static_cast<long long>(front.counter("predictions_checked")),
      static_cast<long long>(front.counter("prediction_odometry")),
      static_cast<long long>(front.counter("prediction_velocity")),
      static_cast<long long>(front.counter("prediction_previous")),
      static_cast<long long>(front.counter("relocalisations")));
  return o;
}

// Clean runs of both front ends, once per binary.
template <class StageT>
const Outcome& clean() {
  static const Outcome o =
      run<StageT>("mit-csail clean", mitCsailLog(), STRATA_MIT_CSAIL_RELATIONS);
  return o;
}

// The reference of a case (tools/battery_table.py): the clean run's error, or for a case that
// keeps one scan in N, the clean trajectory thinned alike and scored alike (what the
// interpolation itself costs on turns).
template <class StageT>
double reference(const nlohmann::json& perturbation) {
  const Outcome& c = clean<StageT>();
  const int keep = perturbation.value("keep_every_scan", 1);
  if (keep == 1) return c.error;
  std::vector<formats::StampedPose> thinned;
  for (std::size_t i = 0; i < c.trajectory.size(); i += static_cast<std::size_t>(keep)) {
    thinned.push_back(c.trajectory[i]);
  }
  return scoreRelations(thinned, STRATA_MIT_CSAIL_RELATIONS, kInterpolateGap).all.trans_mean;
}

template <class StageT>
void checkCase(const char* name, const nlohmann::json& perturbation) {
  SKIP_WITHOUT(STRATA_MIT_CSAIL_CLF);
  const double ref = reference<StageT>(perturbation);
  const double bound = std::max(1.5 * ref, 0.05);
  const auto log = perturbed(mitCsailLog(), perturbation);
  const Outcome o = run<StageT>(name, log, STRATA_MIT_CSAIL_RELATIONS);
  std::printf("%s: reference %.4f m, bound %.4f m\n", name, ref, bound);
  EXPECT_LT(o.error, bound) << name << " " << perturbation.dump();
  // At one scan in eight (2 m apart) the first turn into a new corridor is rejected five times
  // and the local map restarts once (the graph stays connected: the error is the reference's).
  EXPECT_LE(o.resets, perturbation.value("keep_every_scan", 1) >= 8 ? 1 : 0) << name;
}

#define BATTERY_CASE(Name, params)                                                         \
  TEST(MitCsailBattery, Correlative##Name) { checkCase<CorrelativeStage>(#Name, params); } \
  TEST(MitCsailBattery, Icp##Name) { checkCase<IcpStage>(#Name, params); }

BATTERY_CASE(OdometryGapOf2sInTurns, (nlohmann::json{{"odom_gap", 2.0}}))
BATTERY_CASE(OdometryGapOf5sInTurns, (nlohmann::json{{"odom_gap", 5.0}}))
BATTERY_CASE(OdometryJumpOf1rad, (nlohmann::json{{"odom_jump_turn", 1.0}}))
BATTERY_CASE(OdometryReset, (nlohmann::json{{"odom_reset_at", 120.0}}))
// Scans and odometry each held up to 0.5 s past the newest stamp: about 80 % of the messages
// arrive out of stamp order; odom_lookup auto finds the stamps true and puts them back.
BATTERY_CASE(OrderShuffledWithinHalfASecond, (nlohmann::json{{"shuffle_window", 0.5}}))
// The scan rate: both front ends hold at one scan in four and in eight (1 m and 2 m apart on MIT
// CSAIL); slam.icp at one in four only since the correlative search seeds it where the prior is
// wide (0.073 m before, against a bound of 0.059 m).
TEST(MitCsailBattery, CorrelativeOneScanInFour) {
  checkCase<CorrelativeStage>("OneScanInFour", {{"keep_every_scan", 4}});
}
TEST(MitCsailBattery, IcpOneScanInFour) {
  checkCase<IcpStage>("OneScanInFour", {{"keep_every_scan", 4}});
}
TEST(MitCsailBattery, CorrelativeOneScanInEight) {
  checkCase<CorrelativeStage>("OneScanInEight", {{"keep_every_scan", 8}});
}
TEST(MitCsailBattery, IcpOneScanInEight) {
  checkCase<IcpStage>("OneScanInEight", {{"keep_every_scan", 8}});
}

// The sparsest scan rate on the log with the poorest odometry: Intel at one scan in eight
// (0.63 Hz), a fifth of the whole log's cost.
TEST(IntelBattery, CorrelativeOneScanInEight) {
  SKIP_WITHOUT(STRATA_INTEL_BAG);
#ifndef NDEBUG
  GTEST_SKIP() << "Debug build: the Intel log runs in an optimised build";
#endif
  const auto log = perturbed(intelLog(), {{"keep_every_scan", 8}});
  const Outcome o = run<CorrelativeStage>("intel 1 in 8", log, STRATA_INTEL_RELATIONS);
  // The clean run's 0.0188 m (README) thinned alike scores more than 0.05 m where interpolated
  // across Intel's jittered stamps, so the bound is the floor: 0.05 m over the relations whose
  // scans were kept (no interpolation).
  std::vector<formats::StampedPose> exact = o.trajectory;
  const RelationsScore e = scoreRelations(exact, STRATA_INTEL_RELATIONS);
  std::printf("intel 1 in 8, kept scans only: %.4f m over %zu relations\n", e.all.trans_mean,
              e.all.matched);
  EXPECT_GT(e.all.matched, 20u);
  EXPECT_LT(e.all.trans_mean, 0.05);
  EXPECT_EQ(o.resets, 0);
}

}  // namespace
}  // namespace strata::slam
