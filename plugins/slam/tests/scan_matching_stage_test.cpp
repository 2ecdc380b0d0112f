// The stages end to end through FakeStageContext: a simulated drive through the room with
// biased odometry, the too-few-points fallback, odometry that arrives after its scan, and the
// schemas' defaults agreeing with the code's.
#include "scan_matching_stage.h"

#include <gtest/gtest.h>

#include <fstream>

#include "slam_test_util.h"

namespace strata::slam {
namespace {

using namespace strata::slam::testing;

// A drive through the room: scans from the true poses, odometry that over-reads distance by 5 %
// and turns 3 % too far, so that it drifts; every scan's odometry comes right after it.
struct Drive {
  std::vector<Delivery> deliveries;
  std::vector<Pose2d> truth;
};

Drive drive(int steps) {
  const auto world = roomWorld();
  Drive d;
  Pose2d truth{-3.0, -1.2, 0.0}, odom = truth;
  for (int i = 0; i < steps; ++i) {
    const Time stamp = (1000 + i) * kNanosPerSecond / 5;
    auto scan = std::make_shared<msg::LaserScan>(castScan(world, truth, 181, M_PI, 30.0, 0.01, i));
    scan->header.stamp = stamp;
    d.deliveries.push_back({"scan", scan});
    auto o = std::make_shared<msg::Odometry>();
    o->header.stamp = stamp;
    o->pose = odom;
    d.deliveries.push_back({"odom", o});
    d.truth.push_back(truth);
    // Out along y = -1.2, turn, back along y = -0.2 (a U-turn between the pillars).
    const Pose2d step = i < 40 || i >= 60 ? Pose2d{0.1, 0.0, 0.0} : Pose2d{0.05, 0.0, M_PI / 20};
    truth = truth * step;
    odom = odom * Pose2d{step.x * 1.05, step.y, step.theta * 1.03};
  }
  return d;
}

double maxError(const std::vector<Ptr<msg::Pose2D>>& poses, const std::vector<Pose2d>& truth) {
  // Both trajectories start at the same pose: the map frame is the first odometry pose.
  double worst = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    worst =
        std::max(worst, std::hypot(poses[i]->pose.x - truth[i].x, poses[i]->pose.y - truth[i].y));
  }
  return worst;
}

template <class StageT>
void checkDrive() {
  const Drive d = drive(90);
  auto ctx = stageContext(nlohmann::json::object());
  StageT stage;
  const auto poses = runStage(stage, *ctx, d.deliveries);
  ASSERT_EQ(poses.size(), d.truth.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(poses[i]->header.stamp, d.deliveries[2 * i].message->header.stamp);
    EXPECT_EQ(poses[i]->header.frame_id, "map");
  }
  double odom_worst = 0.0;
  for (std::size_t i = 0; i < d.truth.size(); ++i) {
    const auto& o =
        std::static_pointer_cast<const msg::Odometry>(d.deliveries[2 * i + 1].message)->pose;
    odom_worst = std::max(odom_worst, std::hypot(o.x - d.truth[i].x, o.y - d.truth[i].y));
  }
  const double worst = maxError(poses, d.truth);
  std::printf("drive: worst position error %.4f m (odometry %.4f m)\n", worst, odom_worst);
  EXPECT_LT(worst, 0.03);
  EXPECT_GT(odom_worst, 0.2);
  EXPECT_EQ(ctx->counterValue("matches_rejected"), 0);
  EXPECT_EQ(ctx->counterValue("scans"), 90);
  EXPECT_GT(ctx->counterValue("keyframes"), 10);
}

TEST(CorrelativeStage, FollowsASimulatedDriveWhereOdometryDrifts) {
  checkDrive<CorrelativeStage>();
}
TEST(IcpStage, FollowsASimulatedDriveWhereOdometryDrifts) { checkDrive<IcpStage>(); }

template <class StageT>
void checkTooFewPoints() {
  Drive d = drive(10);
  // Scan 5 sees nothing: every beam a max-range miss.
  auto empty = std::make_shared<msg::LaserScan>(
      *std::static_pointer_cast<const msg::LaserScan>(d.deliveries[10].message));
  std::fill(empty->ranges.begin(), empty->ranges.end(), empty->range_max);
  d.deliveries[10].message = empty;
  auto ctx = stageContext(nlohmann::json::object());
  StageT stage;
  const auto poses = runStage(stage, *ctx, d.deliveries);
  ASSERT_EQ(poses.size(), 10u);
  EXPECT_EQ(ctx->counterValue("scans_too_few_points"), 1);
  // Its pose is the odometry prediction from the previous pose: 0.105 m ahead of it.
  const Pose2d step = poses[4]->pose.inverse() * poses[5]->pose;
  EXPECT_NEAR(step.x, 0.105, 1e-9);
  EXPECT_NEAR(step.y, 0.0, 1e-9);
  EXPECT_LT(maxError(poses, d.truth), 0.03);
}

TEST(CorrelativeStage, ScanWithTooFewPointsFallsBackToOdometryAndIsCounted) {
  checkTooFewPoints<CorrelativeStage>();
}
TEST(IcpStage, ScanWithTooFewPointsFallsBackToOdometryAndIsCounted) {
  checkTooFewPoints<IcpStage>();
}

TEST(ScanMatchingStage, ScansWaitForOdometryAndStampsMayGoBackwards) {
  Drive d = drive(20);
  // Odometry arrives only every fourth scan, and at half rate stamps; scan 7's stamp jitters
  // back before scan 6's (as Intel's do).
  std::vector<Delivery> reordered;
  std::vector<Delivery> odom;
  for (std::size_t i = 0; i < d.deliveries.size(); i += 2) {
    reordered.push_back(d.deliveries[i]);
    odom.push_back(d.deliveries[i + 1]);
    if ((i / 2) % 4 == 3) {
      for (auto& o : odom) reordered.push_back(o);
      odom.clear();
    }
  }
  for (auto& o : odom) reordered.push_back(o);
  auto jittered = std::make_shared<msg::LaserScan>(
      *std::static_pointer_cast<const msg::LaserScan>(d.deliveries[14].message));
  jittered->header.stamp -= kNanosPerSecond / 10 + 1000;
  for (auto& r : reordered) {
    if (r.message == d.deliveries[14].message) r.message = jittered;
  }
  auto ctx = stageContext(nlohmann::json::object());
  CorrelativeStage stage;
  const auto poses = runStage(stage, *ctx, reordered);
  ASSERT_EQ(poses.size(), 20u);
  EXPECT_EQ(poses[7]->header.stamp, jittered->header.stamp);
  EXPECT_EQ(ctx->counterValue("scans_odometry_clamped"), 0);
  EXPECT_LT(maxError(poses, d.truth), 0.03);
}

// odom_lookup: arrival. Every stamp, of scans and odometry alike, jitters by up to 0.6 s (as
// Intel's do) while the order is the true one: each scan takes the odometry that arrived last,
// so the drive is followed as if the stamps were clean, and the scan that sees nothing is
// placed by exactly that odometry's delta.
// 30 steps delivered as in Intel's bag: each scan's odometry arrives just before it, and both
// stamps are shifted by -0.3 .. +0.3 s, out of order; scan 12 sees nothing. `stamps`: the
// scans' shifted stamps, in delivery order.
Drive jitteredDrive(std::vector<Time>* stamps) {
  Drive d = drive(30);
  for (std::size_t i = 0; i + 1 < d.deliveries.size(); i += 2) {
    std::swap(d.deliveries[i], d.deliveries[i + 1]);
  }
  auto empty = std::make_shared<msg::LaserScan>(
      *std::static_pointer_cast<const msg::LaserScan>(d.deliveries[25].message));
  std::fill(empty->ranges.begin(), empty->ranges.end(), empty->range_max);
  d.deliveries[25].message = empty;
  for (std::size_t i = 0; i < d.deliveries.size(); ++i) {
    auto& m = d.deliveries[i].message;
    const Time shift = static_cast<Time>((i * 7919) % 13) * kNanosPerSecond / 20 -
                       3 * kNanosPerSecond / 10;  // -0.3 .. +0.3 s, out of order
    if (d.deliveries[i].port == "scan") {
      auto scan =
          std::make_shared<msg::LaserScan>(*std::static_pointer_cast<const msg::LaserScan>(m));
      scan->header.stamp += shift;
      stamps->push_back(scan->header.stamp);
      m = scan;
    } else {
      auto odom =
          std::make_shared<msg::Odometry>(*std::static_pointer_cast<const msg::Odometry>(m));
      odom->header.stamp += shift;
      m = odom;
    }
  }
  return d;
}

TEST(ScanMatchingStage, ArrivalLookupIgnoresJitteredStampsAndUsesTheLastOdometry) {
  std::vector<Time> stamps;
  Drive d = jitteredDrive(&stamps);
  auto ctx = stageContext(nlohmann::json{{"odom_lookup", "arrival"}});
  CorrelativeStage stage;
  const auto poses = runStage(stage, *ctx, d.deliveries);
  ASSERT_EQ(poses.size(), 30u);
  for (std::size_t i = 0; i < poses.size(); ++i) EXPECT_EQ(poses[i]->header.stamp, stamps[i]);
  EXPECT_EQ(ctx->counterValue("scans_too_few_points"), 1);
  EXPECT_EQ(ctx->counterValue("scan_stamps_jittered"), 0);
  EXPECT_EQ(ctx->counterValue("odom_out_of_order"), 0);
  // Scan 12 is placed by the delta of the odometry that arrived before it and before scan 11:
  // one straight step, 0.105 m on the biased odometry, whatever their stamps say.
  const Pose2d step = poses[11]->pose.inverse() * poses[12]->pose;
  EXPECT_NEAR(step.x, 0.105, 1e-9);
  EXPECT_NEAR(step.y, 0.0, 1e-9);
  EXPECT_LT(maxError(poses, d.truth), 0.03);
}

TEST(ScanMatchingStage, StampLookupOnJitteredStampsWarnsAndNamesArrival) {
  std::vector<Time> stamps;
  const Drive jittered = jitteredDrive(&stamps);
  auto ctx = stageContext(nlohmann::json::object());
  CorrelativeStage stage;
  ASSERT_EQ(runStage(stage, *ctx, jittered.deliveries).size(), 30u);
  EXPECT_GE(ctx->counterValue("scan_stamps_jittered") + ctx->counterValue("odom_out_of_order"), 5);
  EXPECT_NE(ctx->logText().find("set odom_lookup: arrival"), std::string::npos) << ctx->logText();
  // Clean stamps: no such warning.
  auto clean_ctx = stageContext(nlohmann::json::object());
  CorrelativeStage clean;
  ASSERT_EQ(runStage(clean, *clean_ctx, drive(30).deliveries).size(), 30u);
  EXPECT_EQ(clean_ctx->logText().find("odom_lookup"), std::string::npos) << clean_ctx->logText();
}

// Odometry that stalls mid-turn (MIT CSAIL's freezes for up to five scans, then jumps): the
// scans during the stall are matched from the previous pose, and the jump after it is applied
// to the pose of the last fresh reading, not on top of the turn already matched.
template <class StageT>
void checkStalledOdometry() {
  Drive d = drive(70);
  const auto frozen = d.deliveries[2 * 44 + 1].message;
  for (int i = 45; i <= 48; ++i) {
    auto o =
        std::make_shared<msg::Odometry>(*std::static_pointer_cast<const msg::Odometry>(frozen));
    o->header.stamp = d.deliveries[2 * i + 1].message->header.stamp;
    d.deliveries[2 * i + 1].message = o;
  }
  auto ctx = stageContext(nlohmann::json::object());
  StageT stage;
  const auto poses = runStage(stage, *ctx, d.deliveries);
  ASSERT_EQ(poses.size(), 70u);
  EXPECT_EQ(ctx->counterValue("odometry_stale"), 4);
  EXPECT_LT(maxError(poses, d.truth), 0.03);
  double worst_heading = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    worst_heading =
        std::max(worst_heading, std::abs(normalizeAngle(poses[i]->pose.theta - d.truth[i].theta)));
  }
  EXPECT_LT(worst_heading, 0.02);
}

// ICP tracks the turn during the stall, so without the rule it would overshoot by the four
// scans' turn (7.5 cm, 4 deg here). (The correlative matcher, whose window is bound to the
// stalled prior, barely tracks it, and is 5 cm off either way.)
TEST(IcpStage, StalledOdometryIsNotCountedTwice) { checkStalledOdometry<IcpStage>(); }

TEST(ScanMatchingStage, WithoutOdometryEveryScanIsStillPlacedAndCounted) {
  Drive d = drive(5);
  std::vector<Delivery> scans;
  for (auto& x : d.deliveries) {
    if (x.port == "scan") scans.push_back(x);
  }
  auto ctx = stageContext(nlohmann::json::object());
  IcpStage stage;
  EXPECT_EQ(runStage(stage, *ctx, scans).size(), 5u);
  EXPECT_EQ(ctx->counterValue("scans_odometry_clamped"), 5);
}

TEST(ScanMatchingStage, ConfigureRejectsWhatTheSchemaCannot) {
  for (const auto& params : {nlohmann::json{{"min_range", 5.0}, {"max_range", 4.0}},
                             nlohmann::json{{"min_correspondence_distance", 0.6}},
                             nlohmann::json{{"odom_lookup", "sideways"}}}) {
    auto ctx = stageContext(params);
    IcpStage stage;
    EXPECT_THROW(stage.configure(*ctx), InputError) << params.dump();
  }
}

// The code's defaults (used when a param is absent, as in these tests) are the schemas'.
TEST(ScanMatchingStage, SchemaDefaultsEqualTheCodesDefaults) {
  for (const char* name : {"slam.correlative", "slam.icp"}) {
    std::ifstream in(std::string(STRATA_SLAM_SCHEMA_DIR) + "/" + name + ".json");
    const nlohmann::json schema = nlohmann::json::parse(in);
    EXPECT_EQ(schema["additionalProperties"], false);
    nlohmann::json defaults = nlohmann::json::object();
    for (const auto& [key, prop] : schema["properties"].items()) defaults[key] = prop["default"];
    const ScanMatchingOptions a = scanMatchingOptions(Params(defaults));
    const ScanMatchingOptions b;
    EXPECT_EQ(a.scan.min_range, b.scan.min_range);
    EXPECT_EQ(a.scan.max_range, b.scan.max_range);
    EXPECT_EQ(a.odom_lookup, b.odom_lookup);
    EXPECT_EQ(a.voxel_size, b.voxel_size);
    EXPECT_EQ(a.min_points, b.min_points);
    EXPECT_EQ(a.motion_sigma_xy[0], b.motion_sigma_xy[0]);
    EXPECT_EQ(a.motion_sigma_xy[1], b.motion_sigma_xy[1]);
    EXPECT_EQ(a.motion_sigma_theta[0], b.motion_sigma_theta[0]);
    EXPECT_EQ(a.motion_sigma_theta[1], b.motion_sigma_theta[1]);
    EXPECT_EQ(a.map.max_keyframes, b.map.max_keyframes);
    EXPECT_EQ(a.map.keyframe_distance, b.map.keyframe_distance);
    EXPECT_EQ(a.map.keyframe_angle, b.map.keyframe_angle);
    if (std::string(name) == "slam.icp") {
      EXPECT_EQ(defaults["thin_cell"].get<double>(), LocalMapOptions{}.thin_cell);
    }
    EXPECT_EQ(a.max_pending_scans, b.max_pending_scans);
    EXPECT_EQ(a.max_consecutive_rejections, b.max_consecutive_rejections);
    EXPECT_EQ(a.max_scan_lead, b.max_scan_lead);
    EXPECT_EQ(a.max_scan_lag, b.max_scan_lag);
    EXPECT_EQ(a.jitter_sigma_xy, b.jitter_sigma_xy);
    EXPECT_EQ(a.jitter_sigma_theta, b.jitter_sigma_theta);
    if (std::string(name) == "slam.correlative") {
      const CorrelativeOptions c = correlativeOptions(Params(defaults)), d;
      EXPECT_EQ(c.linear_window, d.linear_window);
      EXPECT_EQ(c.angular_window, d.angular_window);
      EXPECT_EQ(c.angular_step, d.angular_step);
      EXPECT_EQ(c.window_sigmas, d.window_sigmas);
      EXPECT_EQ(c.refine, d.refine);
      EXPECT_EQ(c.refine_iterations, d.refine_iterations);
      EXPECT_EQ(c.min_score, d.min_score);
      EXPECT_EQ(c.recovery_linear_window, d.recovery_linear_window);
      EXPECT_EQ(c.recovery_angular_window, d.recovery_angular_window);
      const LocalMapOptions m;
      EXPECT_EQ(defaults["resolution"].get<double>(), m.resolution);
      EXPECT_EQ(defaults["likelihood_sigma"].get<double>(), m.sigma);
      EXPECT_EQ(defaults["coarse_factor"].get<int>(), m.coarse_factor);
    } else {
      const IcpOptions c = icpOptions(Params(defaults)), d;
      EXPECT_EQ(c.max_iterations, d.max_iterations);
      EXPECT_EQ(c.max_correspondence_distance, d.max_correspondence_distance);
      EXPECT_EQ(c.min_correspondence_distance, d.min_correspondence_distance);
      EXPECT_EQ(c.gate_shrink, d.gate_shrink);
      EXPECT_EQ(c.huber_delta, d.huber_delta);
      EXPECT_EQ(c.inlier_distance, d.inlier_distance);
      EXPECT_EQ(c.min_inlier_fraction, d.min_inlier_fraction);
      EXPECT_EQ(c.restarts, d.restarts);
      EXPECT_EQ(c.restart_angle, d.restart_angle);
      EXPECT_EQ(c.start_angles, d.start_angles);
      EXPECT_EQ(c.max_prior_sigmas, d.max_prior_sigmas);
    }
  }
}

}  // namespace
}  // namespace strata::slam
