// The stages end to end under StageRunner: a simulated drive through the room with biased
// odometry, the too-few-points fallback, odometry that arrives after its scan, and what the
// stages read from {} being their schemas' defaults.
#include "scan_matching_stage.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <type_traits>

#include "slam_test_util.h"

namespace strata::slam {
namespace {

using namespace strata::slam::testing;
using strata::testing::StageRunner;

// A drive through the room: scans from the true poses, odometry that over-reads distance by 5 %
// and turns 3 % too far, so that it drifts; every scan's odometry comes right after it.
struct Drive {
  std::vector<Delivery> deliveries;
  std::vector<Pose2d> truth;
};

// stop_from..stop_to: scans during which the robot stands still (odometry repeats bit for bit).
Drive drive(int steps, int stop_from = -1, int stop_to = -1) {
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
    if (i >= stop_from && i < stop_to) continue;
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

double worstHeadingOf(const std::vector<Ptr<msg::Pose2D>>& poses,
                      const std::vector<Pose2d>& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    worst = std::max(worst, std::abs(normalizeAngle(poses[i]->pose.theta - truth[i].theta)));
  }
  return worst;
}

template <class StageT>
void checkDrive() {
  const Drive d = drive(90);
  auto runner = StageRunner::of<StageT>(nlohmann::json::object());
  const auto poses = runStage(runner, d.deliveries);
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
  EXPECT_EQ(runner.counter("matches_rejected"), 0);
  EXPECT_EQ(runner.counter("scans"), 90);
  EXPECT_GT(runner.counter("keyframes"), 10);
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
  auto runner = StageRunner::of<StageT>(nlohmann::json::object());
  const auto poses = runStage(runner, d.deliveries);
  ASSERT_EQ(poses.size(), 10u);
  EXPECT_EQ(runner.counter("scans_too_few_points"), 1);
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
  // The stamp rules alone (odom_smoothing 0): every scan finds odometry at its lookup time.
  auto runner = StageRunner::of<CorrelativeStage>(nlohmann::json{{"odom_smoothing", 0.0}});
  const auto poses = runStage(runner, reordered);
  ASSERT_EQ(poses.size(), 20u);
  EXPECT_EQ(poses[7]->header.stamp, jittered->header.stamp);
  EXPECT_EQ(runner.counter("scans_odometry_clamped"), 0) << runner.log();
  EXPECT_LT(maxError(poses, d.truth), 0.03);
  // Smoothed, the scans wait 0.6 s longer; one in four is out of step, so odom_lookup auto
  // switches to arrival with scans still waiting past the newest odometry, which places
  // them (counted clamped). The drive is followed all the same.
  auto smoothed = StageRunner::of<CorrelativeStage>(nlohmann::json::object());
  const auto smoothed_poses = runStage(smoothed, reordered);
  ASSERT_EQ(smoothed_poses.size(), 20u);
  EXPECT_EQ(smoothed.counter("odom_lookup_switched"), 1);
  EXPECT_LE(smoothed.counter("scans_odometry_clamped"), 3);
  EXPECT_LT(maxError(smoothed_poses, d.truth), 0.03);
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
  auto runner = StageRunner::of<CorrelativeStage>(nlohmann::json{{"odom_lookup", "arrival"}});
  const auto poses = runStage(runner, d.deliveries);
  ASSERT_EQ(poses.size(), 30u);
  for (std::size_t i = 0; i < poses.size(); ++i) EXPECT_EQ(poses[i]->header.stamp, stamps[i]);
  EXPECT_EQ(runner.counter("scans_too_few_points"), 1);
  EXPECT_EQ(runner.counter("scan_stamps_jittered"), 0);
  EXPECT_EQ(runner.counter("odom_out_of_order"), 0);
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
  const nlohmann::json stamp = {{"odom_lookup", "stamp"}};
  auto runner = StageRunner::of<CorrelativeStage>(stamp);
  ASSERT_EQ(runStage(runner, jittered.deliveries).size(), 30u);
  EXPECT_GE(runner.counter("scan_stamps_jittered") + runner.counter("odom_out_of_order"), 5);
  EXPECT_NE(runner.log().find("set odom_lookup: arrival"), std::string::npos) << runner.log();
  // Clean stamps: no such warning.
  auto clean_runner = StageRunner::of<CorrelativeStage>(stamp);
  ASSERT_EQ(runStage(clean_runner, drive(30).deliveries).size(), 30u);
  EXPECT_EQ(clean_runner.log().find("odom_lookup"), std::string::npos) << clean_runner.log();
}

// The default, odom_lookup "auto": the jittered log is detected from its own stamps and the
// run goes on with the arrival lookup, once; the clean log is left with the stamp lookup.
TEST(ScanMatchingStage, AutoLookupSwitchesToArrivalOnAJitteredLogOnly) {
  std::vector<Time> stamps;
  const Drive jittered = jitteredDrive(&stamps);
  auto runner = StageRunner::of<CorrelativeStage>(nlohmann::json::object());
  const auto poses = runStage(runner, jittered.deliveries);
  ASSERT_EQ(poses.size(), 30u);
  EXPECT_EQ(runner.counter("odom_lookup_switched"), 1);
  EXPECT_NE(runner.log().find("odom_lookup auto"), std::string::npos) << runner.log();
  EXPECT_EQ(runner.log().find("set odom_lookup: arrival"), std::string::npos) << runner.log();
  EXPECT_LT(maxError(poses, jittered.truth), 0.05) << runner.log();
  auto clean = StageRunner::of<CorrelativeStage>(nlohmann::json::object());
  const Drive d = drive(30);
  const auto clean_poses = runStage(clean, d.deliveries);
  EXPECT_EQ(clean.counter("odom_lookup_switched"), 0);
  EXPECT_LT(maxError(clean_poses, d.truth), 0.03);
}

// A log whose messages were reordered on the way (each held up to 0.5 s, 2.5 scans): the stamps
// are true and the order is not. odom_lookup auto asks the odometry, which draws the shorter path
// in stamp order, trusts the stamps, and puts scans and odometry back in stamp order.
template <class StageT>
void checkShuffledLog() {
  const Drive d = drive(60);
  const auto shuffled = shuffledWithin(d.deliveries, kNanosPerSecond / 2);
  // The scan of each stamp (drive(): every 0.2 s from 200 s).
  const auto truthAt = [&](Time stamp) {
    return d.truth.at(static_cast<std::size_t>(stamp / (kNanosPerSecond / 5) - 1000));
  };
  const auto worst = [&](const std::vector<Ptr<msg::Pose2D>>& poses) {
    double w = 0.0;
    for (const auto& p : poses) {
      const Pose2d t = truthAt(p->header.stamp);
      w = std::max(w, std::hypot(p->pose.x - t.x, p->pose.y - t.y));
    }
    return w;
  };
  auto runner = StageRunner::of<StageT>(nlohmann::json::object());
  const auto poses = runStage(runner, shuffled);
  ASSERT_EQ(poses.size(), 60u);
  EXPECT_EQ(runner.counter("odom_lookup_switched"), 0);
  EXPECT_GT(runner.counter("messages_reordered"), 10);
  EXPECT_NE(runner.log().find("the stamps are taken as true"), std::string::npos) << runner.log();
  // Once the stamps are trusted, the poses come in stamp order (the last 40 scans at least).
  for (std::size_t i = 21; i < poses.size(); ++i) {
    EXPECT_LT(poses[i - 1]->header.stamp, poses[i]->header.stamp) << "pose " << i;
  }
  const double reordered = worst(poses);
  EXPECT_LT(reordered, 0.03);
  // Taken as they arrive (reorder_window 0: nothing held), the scans more than three times as
  // often find odometry out of step (a jittered stamp, odometry dropped, predictions to check).
  // This room is rich enough for the matcher to absorb it (MIT CSAIL's corridors are not: its
  // battery case, 0.21 m as arrived, is in battery_test.cpp).
  auto unordered = StageRunner::of<StageT>(nlohmann::json{{"reorder_window", 0.0}});
  const auto unordered_poses = runStage(unordered, shuffled);
  ASSERT_EQ(unordered_poses.size(), 60u);
  EXPECT_EQ(unordered.counter("messages_reordered"), 0);
  const auto outOfStep = [](const StageRunner& r) {
    return r.counter("scan_stamps_jittered") + r.counter("odom_out_of_order") +
           r.counter("predictions_checked");
  };
  std::printf(
      "shuffled within 0.5 s: worst %.4f m reordered, %.4f m as arrived; out of step "
      "%lld reordered, %lld as arrived\n",
      reordered, worst(unordered_poses), static_cast<long long>(outOfStep(runner)),
      static_cast<long long>(outOfStep(unordered)));
  EXPECT_GT(outOfStep(unordered), 3 * outOfStep(runner));
  EXPECT_LT(worst(unordered_poses), 0.05);
}

TEST(ScanMatchingStage, CorrelativePutsAShuffledLogBackInStampOrder) {
  checkShuffledLog<CorrelativeStage>();
}
TEST(ScanMatchingStage, IcpPutsAShuffledLogBackInStampOrder) { checkShuffledLog<IcpStage>(); }

// Odometry reset to zero mid-run (a driver restart): the jump is counted, the predictions are
// checked against the scan, and the run goes on at the right place.
template <class StageT>
void checkOdometryReset() {
  Drive d = drive(60);
  Pose2d offset;  // odometry from scan 30 on restarts at the origin
  for (std::size_t i = 0; i < d.deliveries.size(); ++i) {
    if (d.deliveries[i].port != "odom") continue;
    auto o = std::make_shared<msg::Odometry>(
        *std::static_pointer_cast<const msg::Odometry>(d.deliveries[i].message));
    if (i / 2 == 30) offset = o->pose.inverse();
    if (i / 2 >= 30) o->pose = offset * o->pose;
    d.deliveries[i].message = o;
  }
  auto runner = StageRunner::of<StageT>(nlohmann::json::object());
  const auto poses = runStage(runner, d.deliveries);
  ASSERT_EQ(poses.size(), 60u);
  EXPECT_EQ(runner.counter("odometry_jumps"), 1);
  EXPECT_EQ(runner.counter("predictions_checked"), 1);
  // The correlative match from the reset odometry's prediction fails; ICP's, whose starts and
  // gate widen with the jump's prior, may find the pose from there too: either way the scan
  // decided, and the pose is right.
  EXPECT_EQ(runner.counter("prediction_odometry") + runner.counter("prediction_velocity") +
                runner.counter("prediction_previous"),
            1);
  EXPECT_NE(runner.log().find("odometry jumped"), std::string::npos) << runner.log();
  EXPECT_LT(maxError(poses, d.truth), 0.03);
  EXPECT_EQ(runner.counter("local_map_resets"), 0);
}

TEST(CorrelativeStage, OdometryResetIsCheckedAgainstTheScan) {
  checkOdometryReset<CorrelativeStage>();
}
TEST(IcpStage, OdometryResetIsCheckedAgainstTheScan) { checkOdometryReset<IcpStage>(); }

// A real turn in one odometry reading (unseen log A: a reading that turned 1.0 rad and moved
// 0.4 m since the previous one): scans and odometry both missing for seven scans of the U-turn,
// so that the next reading has turned 1.1 rad. It looks like a jump, and it is believed,
// because the scan fits the odometry prediction best.
template <class StageT>
void checkRealTurnInOneReading() {
  const Drive full = drive(90);
  Drive d;
  for (int i = 0; i < 90; ++i) {
    if (i >= 43 && i < 50) continue;
    d.deliveries.push_back(full.deliveries[2 * i]);
    d.deliveries.push_back(full.deliveries[2 * i + 1]);
    d.truth.push_back(full.truth[i]);
  }
  auto runner = StageRunner::of<StageT>(nlohmann::json::object());
  const auto poses = runStage(runner, d.deliveries);
  ASSERT_EQ(poses.size(), 83u);
  EXPECT_EQ(runner.counter("odometry_jumps"), 1);
  // The jump's scan kept the odometry prediction (the scan after it asks too, its interval
  // still unusual: any prediction may win there, the poses below are what count).
  EXPECT_GE(runner.counter("prediction_odometry"), 1);
  EXPECT_LE(runner.counter("predictions_checked"), 2);
  EXPECT_LT(maxError(poses, d.truth), 0.03);
  EXPECT_LT(worstHeadingOf(poses, d.truth), 0.02);
  EXPECT_EQ(runner.counter("matches_rejected"), 0);
}

TEST(CorrelativeStage, RealTurnInOneOdometryReadingIsBelieved) {
  checkRealTurnInOneReading<CorrelativeStage>();
}
TEST(IcpStage, RealTurnInOneOdometryReadingIsBelieved) { checkRealTurnInOneReading<IcpStage>(); }

// No odometry at all: every scan is placed by scan matching alone, from the constant-velocity
// prediction, with one warning; the robot's path is still followed.
template <class StageT>
void checkNoOdometry() {
  const Drive d = drive(90);
  std::vector<Delivery> scans;
  for (const auto& x : d.deliveries) {
    if (x.port == "scan") scans.push_back(x);
  }
  auto runner = StageRunner::of<StageT>(nlohmann::json::object());
  const auto poses = runStage(runner, scans);
  ASSERT_EQ(poses.size(), 90u);
  EXPECT_NE(runner.log().find("no odometry received"), std::string::npos) << runner.log();
  EXPECT_GT(runner.counter("prediction_velocity"), 60);
  // Without odometry the map frame is the first scan's: the path relative to it.
  double worst = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Pose2d est = poses[0]->pose.inverse() * poses[i]->pose;
    const Pose2d truth = d.truth[0].inverse() * d.truth[i];
    worst = std::max(worst, std::hypot(est.x - truth.x, est.y - truth.y));
  }
  EXPECT_LT(worst, 0.05);
  EXPECT_EQ(runner.counter("local_map_resets"), 0);
}

TEST(CorrelativeStage, WithoutOdometryTheScansAloneFollowThePath) {
  checkNoOdometry<CorrelativeStage>();
}
TEST(IcpStage, WithoutOdometryTheScansAloneFollowThePath) { checkNoOdometry<IcpStage>(); }

// A laser mounted upside down lists its beams the other way round (negative angle_increment,
// angle_min at the left end): the same scans reversed give the same poses.
template <class StageT>
void checkUpsideDownLaser() {
  const Drive d = drive(60);
  Drive flipped = d;
  for (auto& x : flipped.deliveries) {
    if (x.port != "scan") continue;
    auto s = std::make_shared<msg::LaserScan>(
        *std::static_pointer_cast<const msg::LaserScan>(x.message));
    std::reverse(s->ranges.begin(), s->ranges.end());
    s->angle_min = s->angle_min + s->angle_increment * static_cast<float>(s->ranges.size() - 1);
    s->angle_increment = -s->angle_increment;
    x.message = s;
  }
  auto a = StageRunner::of<StageT>(nlohmann::json::object());
  auto b = StageRunner::of<StageT>(nlohmann::json::object());
  const auto upright = runStage(a, d.deliveries);
  const auto upside_down = runStage(b, flipped.deliveries);
  ASSERT_EQ(upside_down.size(), upright.size());
  EXPECT_LT(maxError(upside_down, d.truth), 0.03);
  for (std::size_t i = 0; i < upright.size(); ++i) {
    // The voxel filter keeps the first point of a cell, so the two see slightly other points:
    // within the matchers' own scatter (5 mm, as standing still).
    EXPECT_NEAR(upside_down[i]->pose.x, upright[i]->pose.x, 5e-3) << i;
    EXPECT_NEAR(upside_down[i]->pose.y, upright[i]->pose.y, 5e-3) << i;
  }
}

TEST(CorrelativeStage, UpsideDownLaserGivesTheSamePoses) {
  checkUpsideDownLaser<CorrelativeStage>();
}
TEST(IcpStage, UpsideDownLaserGivesTheSamePoses) { checkUpsideDownLaser<IcpStage>(); }

// A kidnap: the robot pushed 0.6 m sideways between two scans, odometry unaware. The match from
// the odometry prediction is rejected; the relocalisation finds the robot, and the path goes on
// without a local-map restart.
template <class StageT>
void checkKidnap() {
  Drive d = drive(90);
  // From scan 20 on, odometry's later path lacks the push: the scans see the robot 0.6 m to its
  // left of where odometry puts it.
  for (std::size_t i = 0; i < d.deliveries.size(); ++i) {
    if (d.deliveries[i].port != "odom" || i / 2 < 20) continue;
    auto o = std::make_shared<msg::Odometry>(
        *std::static_pointer_cast<const msg::Odometry>(d.deliveries[i].message));
    o->pose = o->pose * Pose2d{0.0, -0.6, 0.0};
    d.deliveries[i].message = o;
  }
  auto runner = StageRunner::of<StageT>(nlohmann::json::object());
  const auto poses = runStage(runner, d.deliveries);
  ASSERT_EQ(poses.size(), 90u);
  EXPECT_EQ(runner.counter("local_map_resets"), 0);
  // Every scan from the third after the push on is back within 3 cm.
  double worst = 0.0;
  for (std::size_t i = 23; i < poses.size(); ++i) {
    worst = std::max(worst,
                     std::hypot(poses[i]->pose.x - d.truth[i].x, poses[i]->pose.y - d.truth[i].y));
  }
  EXPECT_LT(worst, 0.03);
}

TEST(CorrelativeStage, KidnapIsFoundAgain) { checkKidnap<CorrelativeStage>(); }
TEST(IcpStage, KidnapIsFoundAgain) { checkKidnap<IcpStage>(); }

// Odometry that stalls mid-turn (MIT CSAIL's freezes for up to five scans, then jumps).
// By default (odom_smoothing 0.6 s) the scans during the stall read their odometry off the
// path at the length fitted over the samples around them: they move on, and none is stale.
// With odom_smoothing 0 the scans during the stall are stale, matched from the previous pose,
// and the jump after it is applied to the pose of the last fresh reading, not on top of the
// turn already matched.
Drive stalledDrive() {
  Drive d = drive(70);
  const auto frozen = d.deliveries[2 * 44 + 1].message;
  for (int i = 45; i <= 48; ++i) {
    auto o =
        std::make_shared<msg::Odometry>(*std::static_pointer_cast<const msg::Odometry>(frozen));
    o->header.stamp = d.deliveries[2 * i + 1].message->header.stamp;
    d.deliveries[2 * i + 1].message = o;
  }
  return d;
}

template <class StageT>
void checkStalledOdometry(double smoothing) {
  const Drive d = stalledDrive();
  auto runner = StageRunner::of<StageT>(nlohmann::json{{"odom_smoothing", smoothing}});
  const auto poses = runStage(runner, d.deliveries);
  ASSERT_EQ(poses.size(), 70u);
  EXPECT_EQ(runner.counter("odometry_stale"), smoothing > 0 ? 0 : 4);
  EXPECT_LT(maxError(poses, d.truth), 0.03);
  EXPECT_LT(worstHeadingOf(poses, d.truth), 0.02);
}

// ICP tracks the turn during the stall, so without the stale rule it would overshoot by the four
// scans' turn (7.5 cm, 4 deg here). The correlative matcher, whose window is bound to the
// stalled prior, barely tracks it (5 cm off either way) unless the odometry is smoothed.
TEST(IcpStage, StalledOdometryIsNotCountedTwice) { checkStalledOdometry<IcpStage>(0.0); }
TEST(IcpStage, StalledOdometryIsSmoothedOver) { checkStalledOdometry<IcpStage>(0.6); }
TEST(CorrelativeStage, StalledOdometryIsSmoothedOver) {
  checkStalledOdometry<CorrelativeStage>(0.6);
}

// A robot standing still for 4 s (odometry repeats bit for bit) is not smoothed into a crawl:
// the scans whose smoothing window lies wholly in the stop are stale, predicted where they
// stand, and every scan of the stop stays put.
template <class StageT>
void checkStandingStill() {
  const Drive d = drive(60, 20, 40);
  auto runner = StageRunner::of<StageT>(nlohmann::json::object());
  const auto poses = runStage(runner, d.deliveries);
  ASSERT_EQ(poses.size(), 60u);
  // Scans 21-39 stand where scan 20 does; those 0.6 s or more from either end have a
  // window of repeats only (24 to 37).
  EXPECT_GE(runner.counter("odometry_stale"), 14);
  // A stop this sudden (0.5 m/s to nothing between two scans) lags the fitted path by a few
  // centimetres at its ends, which the matcher takes back to within 2 cm (correlative: 1.6 cm
  // at scans 21-23; 7 mm without smoothing); no crawl in the middle: scans 26-37 stand within
  // 5 mm of one another (the matchers' own scatter, smoothing or not).
  EXPECT_LT(maxError(poses, d.truth), 0.02);
  for (int i = 27; i <= 37; ++i) {
    EXPECT_LT(
        std::hypot(poses[i]->pose.x - poses[26]->pose.x, poses[i]->pose.y - poses[26]->pose.y),
        0.005)
        << "scan " << i;
  }
}

TEST(CorrelativeStage, StandingStillIsNotAStall) { checkStandingStill<CorrelativeStage>(); }
TEST(IcpStage, StandingStillIsNotAStall) { checkStandingStill<IcpStage>(); }

TEST(ScanMatchingStage, WithoutOdometryEveryScanIsStillPlacedAndCounted) {
  Drive d = drive(5);
  std::vector<Delivery> scans;
  for (auto& x : d.deliveries) {
    if (x.port == "scan") scans.push_back(x);
  }
  auto runner = StageRunner::of<IcpStage>(nlohmann::json::object());
  EXPECT_EQ(runStage(runner, scans).size(), 5u);
  EXPECT_EQ(runner.counter("scans_odometry_clamped"), 5);
}

TEST(ScanMatchingStage, ConfigureRejectsWhatTheSchemaCannot) {
  for (const auto& params : {nlohmann::json{{"min_range", 5.0}, {"max_range", 4.0}},
                             nlohmann::json{{"min_correspondence_distance", 0.6}},
                             nlohmann::json{{"odom_lookup", "sideways"}}}) {
    EXPECT_THROW(StageRunner::of<IcpStage>(params), InputError) << params.dump();
  }
}

// Configured on {}, each stage reads its schema's defaults and nothing of its own: every param
// of both schemas has a default, and the options each stage resolved are those defaults.
template <class StageT>
void checkDefaults() {
  auto runner = StageRunner::of<StageT>();
  const nlohmann::json schema = nlohmann::json::parse(StageT::spec().params_schema);
  EXPECT_FALSE(schema.contains("required"));
  nlohmann::json d = nlohmann::json::object();
  for (const auto& [key, prop] : schema["properties"].items()) {
    EXPECT_TRUE(prop.contains("default")) << key;
    d[key] = prop["default"];
  }
  const auto& stage = runner.template as<StageT>();
  const ScanMatchingOptions& a = stage.options();
  EXPECT_EQ(a.scan.laser_pose.x, d["laser_pose"][0].get<double>());
  EXPECT_EQ(a.scan.laser_pose.y, d["laser_pose"][1].get<double>());
  EXPECT_EQ(a.scan.laser_pose.theta, d["laser_pose"][2].get<double>());
  EXPECT_EQ(a.scan.min_range, d["min_range"].get<double>());
  EXPECT_EQ(a.scan.max_range, d["max_range"].get<double>());
  EXPECT_EQ(a.odom_lookup == OdomLookup::kArrival ? "arrival"
            : a.odom_lookup == OdomLookup::kStamp ? "stamp"
                                                  : "auto",
            d["odom_lookup"]);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a.odometry_jump[i], d["odometry_jump"][i].get<double>());
  EXPECT_EQ(a.voxel_size, d["voxel_size"].get<double>());
  EXPECT_EQ(a.adaptive_min_points, d["adaptive_min_points"].get<int>());
  EXPECT_EQ(a.adaptive_max_voxel, d["adaptive_max_voxel"].get<double>());
  EXPECT_EQ(a.keyframe_min_points, d["keyframe_min_points"].get<int>());
  EXPECT_EQ(a.min_points, d["min_points"].get<int>());
  EXPECT_EQ(a.motion_sigma_xy[0], d["motion_sigma_xy"][0].get<double>());
  EXPECT_EQ(a.motion_sigma_xy[1], d["motion_sigma_xy"][1].get<double>());
  EXPECT_EQ(a.motion_sigma_theta[0], d["motion_sigma_theta"][0].get<double>());
  EXPECT_EQ(a.motion_sigma_theta[1], d["motion_sigma_theta"][1].get<double>());
  EXPECT_EQ(a.motion_sigma_theta_per_metre, d["motion_sigma_theta_per_metre"].get<double>());
  const LocalMapOptions& m = stage.localMap().options();
  EXPECT_EQ(m.max_keyframes, d["map_keyframes"].get<int>());
  EXPECT_EQ(m.keyframe_distance, d["keyframe_distance"].get<double>());
  EXPECT_EQ(m.keyframe_angle, d["keyframe_angle"].get<double>());
  EXPECT_EQ(a.max_pending_scans, d["max_pending_scans"].get<int>());
  EXPECT_EQ(a.max_consecutive_rejections, d["max_consecutive_rejections"].get<int>());
  EXPECT_EQ(a.max_scan_lead, fromSeconds(d["max_scan_lead"].get<double>()));
  EXPECT_EQ(a.max_scan_lag, fromSeconds(d["max_scan_lag"].get<double>()));
  EXPECT_EQ(a.jitter_sigma_xy, d["jitter_sigma_xy"].get<double>());
  EXPECT_EQ(a.jitter_sigma_theta, d["jitter_sigma_theta"].get<double>());
  EXPECT_EQ(a.prediction_tie, d["prediction_tie"].get<double>());
  EXPECT_EQ(a.relocalise_after, d["relocalise_after"].get<int>());
  EXPECT_EQ(a.relocalise_window[0], d["relocalise_window"][0].get<double>());
  EXPECT_EQ(a.relocalise_window[1], d["relocalise_window"][1].get<double>());
  EXPECT_EQ(a.relocalise_min_score, d["relocalise_min_score"].get<double>());
  EXPECT_EQ(a.divergence_warn_share, d["divergence_warn_share"].get<double>());
  EXPECT_EQ(a.odd_warn_share, d["odd_warn_share"].get<double>());
  // What configureMatcher() reads from the same default-filled params.
  const Params filled(runner.params());
  if (std::is_same_v<StageT, CorrelativeStage>) {
    EXPECT_EQ(m.resolution, d["resolution"].get<double>());
    EXPECT_EQ(m.sigma, d["likelihood_sigma"].get<double>());
    EXPECT_EQ(m.coarse_factor, d["coarse_factor"].get<int>());
    const CorrelativeOptions c = correlativeOptions(filled);
    EXPECT_EQ(c.linear_window, d["linear_window"].get<double>());
    EXPECT_EQ(c.angular_window, d["angular_window"].get<double>());
    EXPECT_EQ(c.angular_step, d["angular_step"].get<double>());
    EXPECT_EQ(c.window_sigmas, d["window_sigmas"].get<double>());
    EXPECT_EQ(c.refine, d["refine"].get<bool>());
    EXPECT_EQ(c.refine_iterations, d["refine_iterations"].get<int>());
    EXPECT_EQ(c.min_score, d["min_score"].get<double>());
    EXPECT_EQ(c.min_overlap, d["min_overlap"].get<double>());
    EXPECT_EQ(c.recovery_linear_window, d["recovery_linear_window"].get<double>());
    EXPECT_EQ(c.recovery_angular_window, d["recovery_angular_window"].get<double>());
  } else {
    EXPECT_EQ(m.thin_cell, d["thin_cell"].get<double>());
    const IcpOptions c = icpOptions(filled);
    EXPECT_EQ(c.max_iterations, d["max_iterations"].get<int>());
    EXPECT_EQ(c.max_correspondence_distance, d["max_correspondence_distance"].get<double>());
    EXPECT_EQ(c.min_correspondence_distance, d["min_correspondence_distance"].get<double>());
    EXPECT_EQ(c.gate_shrink, d["gate_shrink"].get<double>());
    EXPECT_EQ(c.huber_delta, d["huber_delta"].get<double>());
    EXPECT_EQ(c.inlier_distance, d["inlier_distance"].get<double>());
    EXPECT_EQ(c.min_inlier_fraction, d["min_inlier_fraction"].get<double>());
    EXPECT_EQ(c.restarts, d["restarts"].get<int>());
    EXPECT_EQ(c.restart_angle, d["restart_angle"].get<double>());
    EXPECT_EQ(c.start_angles, d["start_angles"].get<int>());
    EXPECT_EQ(c.max_prior_sigmas, d["max_prior_sigmas"].get<double>());
  }
}

TEST(SlamStages, EverySchemaDefaultIsWhatTheStageReadsFromEmptyParams) {
  checkDefaults<CorrelativeStage>();
  checkDefaults<IcpStage>();
}

}  // namespace
}  // namespace strata::slam
