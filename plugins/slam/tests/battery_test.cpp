// The perturbed-log battery of issue #24, its cheap cases: MIT CSAIL (1,988 scans) perturbed by
// perturb.laser_odom (the stage the sweep uses, plugins/perturb), each front end with
// slam.pose_graph behind it, scored with the relations metric against the unperturbed log's
// relations (relations whose scan was dropped are left out). A case passes within 1.5x of the
// clean run's error, or within 0.05 m where 1.5x is smaller (today: 0.05 m for both front
// ends). The whole battery, Intel included, is `strata sweep sweeps/slam_battery.yaml`
// (README); Intel at one scan in eight is here too, as the sparsest case.
#include <gtest/gtest.h>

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

namespace fs = std::filesystem;
using namespace strata::slam::testing;
using strata::testing::StageRunner;

#define SKIP_WITHOUT(path) \
  if (!fs::exists(path)) GTEST_SKIP() << "data not found: " << (path)

// The log through perturb.laser_odom, in the order it emits (one message per input, none held:
// no shuffle_window here).
std::vector<Delivery> perturbed(const std::vector<Delivery>& log, const nlohmann::json& params) {
  using perturb::LaserOdomPerturb;
  auto r = StageRunner::of<LaserOdomPerturb>(params);
  std::vector<Delivery> out;
  std::size_t scans = 0, odoms = 0;
  const auto collect = [&] {
    const auto s = r.outputs(LaserOdomPerturb::kScan);
    const auto o = r.outputs(LaserOdomPerturb::kOdom);
    for (; scans < s.size(); ++scans) out.push_back({"scan", s[scans]});
    for (; odoms < o.size(); ++odoms) out.push_back({"odom", o[odoms]});
  };
  for (const auto& d : log) {
    if (d.port == "scan") {
      r.push(LaserOdomPerturb::kScan, std::static_pointer_cast<const msg::LaserScan>(d.message));
    } else {
      r.push(LaserOdomPerturb::kOdom, std::static_pointer_cast<const msg::Odometry>(d.message));
    }
    collect();
  }
  r.finish();
  collect();
  return out;
}

struct Outcome {
  double error = 0.0;  // relations, mean translation (m)
  std::int64_t rejected = 0, resets = 0;
};

template <class StageT>
Outcome run(const char* name, const std::vector<Delivery>& log, const std::string& relations,
            nlohmann::json params = nlohmann::json::object()) {
  auto front = StageRunner::of<StageT>(std::move(params));
  auto graph = StageRunner::of<PoseGraphStage>(nlohmann::json::object());
  const auto poses = runStage(front, log);
  const auto trajectory = runBackEnd(graph, log, poses);
  const RelationsScore e = scoreRelations(trajectoryOf(trajectory), relations);
  Outcome o{e.all.trans_mean, front.counter("matches_rejected"), front.counter("local_map_resets")};
  std::printf("%s: %.4f m over %zu relations (%zu left out); rejected %lld, restarts %lld, "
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

const std::vector<Delivery>& mitCsail() {
  static const std::vector<Delivery> d = readCarmen(STRATA_MIT_CSAIL_CLF);
  return d;
}

// Clean runs of both front ends, once per binary.
template <class StageT>
double clean() {
  static const double e =
      run<StageT>("mit-csail clean", mitCsail(), STRATA_MIT_CSAIL_RELATIONS).error;
  return e;
}

template <class StageT>
void checkCase(const char* name, const nlohmann::json& perturbation) {
  SKIP_WITHOUT(STRATA_MIT_CSAIL_CLF);
  const double bound = std::max(1.5 * clean<StageT>(), 0.05);
  const auto log = perturbed(mitCsail(), perturbation);
  const Outcome o = run<StageT>(name, log, STRATA_MIT_CSAIL_RELATIONS);
  EXPECT_LT(o.error, bound) << name << " " << perturbation.dump();
  EXPECT_EQ(o.resets, 0) << name;
}

#define BATTERY_CASE(Name, params)                                                   \
  TEST(MitCsailBattery, Correlative##Name) { checkCase<CorrelativeStage>(#Name, params); } \
  TEST(MitCsailBattery, Icp##Name) { checkCase<IcpStage>(#Name, params); }

BATTERY_CASE(OneScanInFour, (nlohmann::json{{"keep_every_scan", 4}}))
BATTERY_CASE(OneScanInEight, (nlohmann::json{{"keep_every_scan", 8}}))
BATTERY_CASE(OdometryGapOf2sInTurns, (nlohmann::json{{"odom_gap", 2.0}}))
BATTERY_CASE(OdometryGapOf5sInTurns, (nlohmann::json{{"odom_gap", 5.0}}))
BATTERY_CASE(OdometryJumpOf1rad, (nlohmann::json{{"odom_jump_turn", 1.0}}))
BATTERY_CASE(OdometryReset, (nlohmann::json{{"odom_reset_at", 120.0}}))

// The sparsest scan rate on the log with the poorest odometry: Intel at one scan in eight
// (0.63 Hz), a fifth of the whole log's cost.
TEST(IntelBattery, CorrelativeOneScanInEight) {
  SKIP_WITHOUT(STRATA_INTEL_BAG);
#ifndef NDEBUG
  GTEST_SKIP() << "Debug build: the Intel log runs in an optimised build";
#endif
  static const std::vector<Delivery> intel = readRosbag(STRATA_INTEL_BAG);
  const auto log = perturbed(intel, {{"keep_every_scan", 8}});
  const Outcome o = run<CorrelativeStage>("intel 1 in 8", log, STRATA_INTEL_RELATIONS);
  // Clean: 0.0186 m (README), so the bound is 0.05 m.
  EXPECT_LT(o.error, 0.05);
  EXPECT_EQ(o.resets, 0);
}

}  // namespace
}  // namespace strata::slam
