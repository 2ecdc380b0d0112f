// Tests of the perturb.laser_odom stage under StageRunner: each perturbation's rule, asserted on
// what the stage emits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <vector>

#include "laser_odom_perturb.h"
#include "strata/testing.h"

namespace strata::perturb {
namespace {

using strata::testing::StageRunner;
using Path = std::function<Pose2d(double)>;  // the robot's true pose at t seconds

constexpr Time kStart = 1000 * kNanosPerSecond;
constexpr int kBeams = 360;

Time at(double seconds) { return kStart + fromSeconds(seconds); }

// A scan whose beam i reads 1 + 0.01 i (so a range names its input beam), intensity i.
std::shared_ptr<msg::LaserScan> makeScan(Time stamp) {
  auto s = std::make_shared<msg::LaserScan>();
  s->header = {stamp, "laser"};
  s->angle_min = -1.5f;
  s->angle_increment = 3.0f / kBeams;
  s->time_increment = 1e-4f;
  s->scan_time = 0.1f;
  s->range_max = 30.f;
  for (int i = 0; i < kBeams; ++i) {
    s->ranges.push_back(1.f + 0.01f * static_cast<float>(i));
    s->intensities.push_back(static_cast<float>(i));
  }
  return s;
}

std::shared_ptr<msg::Odometry> makeOdom(Time stamp, Pose2d pose) {
  auto o = std::make_shared<msg::Odometry>();
  o->header = {stamp, "odom"};
  o->pose = pose;
  o->vx = 0.5;
  o->wz = 0.1;
  return o;
}

// A log of `seconds`: scans at 10 Hz (offset 0.025 s), odometry at 20 Hz along `path`, merged by
// stamp as a driver plays it.
struct Log {
  std::vector<std::pair<bool, MessagePtr>> items;  // (is scan, message)
  std::vector<Ptr<msg::LaserScan>> scans;
  std::vector<Ptr<msg::Odometry>> odom;
};

Log makeLog(
    double seconds, const Path& path = [](double) { return Pose2d{}; }) {
  Log log;
  for (int k = 0; k * 0.05 < seconds; ++k) {
    const double t = k * 0.05;
    auto o = makeOdom(at(t), path(t));
    log.odom.push_back(o);
    log.items.emplace_back(false, o);
    if (k % 2 == 0) {
      auto s = makeScan(at(t + 0.025));
      log.scans.push_back(s);
      log.items.emplace_back(true, s);
    }
  }
  return log;
}

StageRunner run(const nlohmann::json& params, const Log& log) {
  auto runner = StageRunner::of<LaserOdomPerturb>(params);
  for (const auto& [scan, m] : log.items) {
    if (scan) {
      runner.push(LaserOdomPerturb::kScan, std::static_pointer_cast<const msg::LaserScan>(m));
    } else {
      runner.push(LaserOdomPerturb::kOdom, std::static_pointer_cast<const msg::Odometry>(m));
    }
  }
  runner.finish();
  return runner;
}

// Straight at 0.5 m/s, with a counter-clockwise turn at 0.5 rad/s from each of `turns` seconds
// for 6 s (3 rad).
Path turningPath(std::vector<double> turns) {
  return [turns](double t) {
    double heading = 0;
    for (double s : turns) heading += 0.5 * std::clamp(t - s, 0.0, 6.0);
    return Pose2d{0.5 * t, 0.0, normalizeAngle(heading)};
  };
}

// Where `odom` (a subset of the log's, in order) left readings out: the stamps removed.
std::vector<Time> removed(const Log& log, const std::vector<Ptr<msg::Odometry>>& odom) {
  std::set<Time> kept;
  for (const auto& o : odom) kept.insert(o->header.stamp);
  std::vector<Time> out;
  for (const auto& o : log.odom) {
    if (!kept.count(o->header.stamp)) out.push_back(o->header.stamp);
  }
  return out;
}

TEST(PerturbLaserOdom, DefaultsPassEveryMessageUnchangedInOrder) {
  const Log log = makeLog(40, turningPath({20}));
  auto runner = run(nlohmann::json::object(), log);
  const auto& out = runner.emitted();
  ASSERT_EQ(out.size(), log.items.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].port, log.items[i].first ? "scan" : "odom");
    EXPECT_EQ(out[i].message, log.items[i].second) << i;  // the same message: bytes equal
  }
  for (const auto& name : runner.counterNames()) EXPECT_EQ(runner.counter(name), 0) << name;
  EXPECT_NE(runner.log().find("[info] scans 400 in, 400 out"), std::string::npos) << runner.log();
  EXPECT_TRUE(runner.warnings().empty());
}

TEST(PerturbLaserOdom, KeepEveryScanKeepsScansZeroNTwoN) {
  const Log log = makeLog(1.0);  // 10 scans
  auto runner = run({{"keep_every_scan", 4}}, log);
  const auto scans = runner.outputs(LaserOdomPerturb::kScan);
  ASSERT_EQ(scans.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(scans[k], log.scans[4 * k]);
  EXPECT_EQ(runner.outputs(LaserOdomPerturb::kOdom).size(), log.odom.size());
  EXPECT_EQ(runner.counter("scans_dropped"), 7);
}

TEST(PerturbLaserOdom, BeamDecimationKeepsEveryKthBeamAtItsAngle) {
  const Log log = makeLog(1.0);
  auto runner = run({{"beam_decimation", 2}}, log);
  const auto scans = runner.outputs(LaserOdomPerturb::kScan);
  ASSERT_EQ(scans.size(), log.scans.size());
  const auto& in = *log.scans[0];
  for (const auto& s : scans) {
    ASSERT_EQ(s->ranges.size(), kBeams / 2u);
    ASSERT_EQ(s->intensities.size(), kBeams / 2u);
    EXPECT_FLOAT_EQ(s->angle_increment, 2 * in.angle_increment);
    EXPECT_FLOAT_EQ(s->time_increment, 2 * in.time_increment);
    EXPECT_EQ(s->angle_min, in.angle_min);
    for (std::size_t i = 0; i < s->ranges.size(); ++i) {
      EXPECT_EQ(s->ranges[i], in.ranges[2 * i]);
      EXPECT_EQ(s->intensities[i], in.intensities[2 * i]);
      EXPECT_NEAR(s->angle_min + i * s->angle_increment, in.angle_min + 2 * i * in.angle_increment,
                  1e-5);
    }
  }
  EXPECT_EQ(runner.counter("beams_dropped"), static_cast<std::int64_t>(scans.size()) * kBeams / 2);
}

TEST(PerturbLaserOdom, BeamCountJitterVariesCountsWithinBoundsAndKeepsAngles) {
  const Log log = makeLog(20);  // 200 scans
  auto runner = run({{"beam_count_jitter", 0.2}}, log);
  const auto scans = runner.outputs(LaserOdomPerturb::kScan);
  ASSERT_EQ(scans.size(), 200u);
  std::set<std::size_t> counts;
  std::int64_t dropped = 0;
  const auto& in = *log.scans[0];
  for (const auto& s : scans) {
    const std::size_t n = s->ranges.size();
    EXPECT_GE(n, kBeams - 72u);
    EXPECT_LE(n, static_cast<std::size_t>(kBeams));
    ASSERT_EQ(s->intensities.size(), n);
    counts.insert(n);
    dropped += kBeams - static_cast<std::int64_t>(n);
    // Beam 0 of the output is input beam `head`, and angles follow it.
    const auto head = static_cast<std::size_t>(s->intensities[0]);
    EXPECT_NEAR(s->angle_min, in.angle_min + head * in.angle_increment, 1e-5);
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(s->ranges[i], in.ranges[head + i]);
  }
  EXPECT_GT(counts.size(), 20u);
  EXPECT_EQ(runner.counter("beams_dropped"), dropped);
}

TEST(PerturbLaserOdom, InvalidBeamFractionIsHalfMaxRangeHalfInvalid) {
  const Log log = makeLog(50);  // 500 scans
  auto runner = run({{"invalid_beam_fraction", 0.3}}, log);
  std::map<std::string, double> kinds;
  double beams = 0;
  for (const auto& s : runner.outputs(LaserOdomPerturb::kScan)) {
    for (std::size_t i = 0; i < s->ranges.size(); ++i) {
      const float r = s->ranges[i];
      beams += 1;
      if (std::isnan(r)) kinds["nan"] += 1;
      if (r == 0.f) kinds["zero"] += 1;
      if (r == s->range_max) kinds["max"] += 1;
      if (r > s->range_max) kinds["above"] += 1;
    }
  }
  const double invalid = (kinds["nan"] + kinds["zero"]) / beams;
  const double max_range = (kinds["max"] + kinds["above"]) / beams;
  EXPECT_NEAR(invalid + max_range, 0.3, 0.03);
  EXPECT_NEAR(invalid, 0.15, 0.03);
  EXPECT_NEAR(max_range, 0.15, 0.03);
  for (const char* k : {"nan", "zero", "max", "above"}) EXPECT_GT(kinds[k], 0) << k;
  EXPECT_EQ(runner.counter("beams_invalidated"), 500 * 108);
}

TEST(PerturbLaserOdom, OdomGapRemovesTheStatedTimeAtATurnAndNothingElse) {
  // Turns at 5 s (before spacing/2), 40 s (the gap) and 60 s (within the spacing of 40 s).
  const Log log = makeLog(80, turningPath({5, 40, 60}));
  auto runner = run({{"odom_gap", 2.0}}, log);
  const auto gone = removed(log, runner.outputs(LaserOdomPerturb::kOdom));
  ASSERT_EQ(gone.size(), 40u);  // 2 s at 20 Hz
  EXPECT_GE(gone.front(), at(40.0));
  EXPECT_LE(gone.front(), at(40.5));  // the rate over 0.5 s exceeds 0.2 rad/s by then
  EXPECT_NEAR(toSeconds(gone.back() - gone.front()), 1.95, 1e-6);  // contiguous, [t, t + 2 s)
  EXPECT_EQ(runner.counter("odom_gaps"), 1);
  EXPECT_EQ(runner.counter("odom_dropped"), 40);
  EXPECT_EQ(runner.outputs(LaserOdomPerturb::kScan).size(), log.scans.size());
}

TEST(PerturbLaserOdom, OdomJumpTurnMakesOneReadingJumpByTheAngle) {
  const Log log = makeLog(80, turningPath({40}));
  auto runner = run({{"odom_jump_turn", 0.5}}, log);
  const auto odom = runner.outputs(LaserOdomPerturb::kOdom);
  ASSERT_LT(odom.size(), log.odom.size());
  int jumps = 0;
  for (std::size_t i = 1; i < odom.size(); ++i) {
    if (odom[i]->header.stamp - odom[i - 1]->header.stamp < fromSeconds(0.06)) continue;
    ++jumps;
    EXPECT_GE(std::abs(normalizeAngle(odom[i]->pose.theta - odom[i - 1]->pose.theta)), 0.5);
    EXPECT_LT(std::abs(normalizeAngle(odom[i]->pose.theta - odom[i - 1]->pose.theta)), 0.55);
  }
  EXPECT_EQ(jumps, 1);
  EXPECT_EQ(runner.counter("odom_jumps"), 1);
  EXPECT_EQ(runner.counter("odom_dropped"),
            static_cast<std::int64_t>(log.odom.size() - odom.size()));
}

TEST(PerturbLaserOdom, ResetStartsAtTheOriginAndKeepsIncrements) {
  const Log log = makeLog(30, [](double t) { return Pose2d{3 + t, 2 - 0.2 * t, 0.1 * t}; });
  auto runner = run({{"odom_reset_at", 10.0}}, log);
  const auto odom = runner.outputs(LaserOdomPerturb::kOdom);
  ASSERT_EQ(odom.size(), log.odom.size());
  for (std::size_t i = 0; i < odom.size(); ++i) {
    const bool after = log.odom[i]->header.stamp >= at(10.0) - 1000;  // stamps are rounded
    if (!after) {
      EXPECT_EQ(odom[i], log.odom[i]);
    } else if (log.odom[i - 1]->header.stamp < at(10.0) - 1000) {
      EXPECT_EQ(odom[i]->pose.x, 0.0);
      EXPECT_EQ(odom[i]->pose.y, 0.0);
      EXPECT_EQ(odom[i]->pose.theta, 0.0);
    }
    if (i == 0) continue;
    const Pose2d a = log.odom[i - 1]->pose.inverse() * log.odom[i]->pose;
    const Pose2d b = odom[i - 1]->pose.inverse() * odom[i]->pose;
    if (after && log.odom[i - 1]->header.stamp < at(10.0) - 1000) continue;  // the reset itself
    EXPECT_NEAR(a.x, b.x, 1e-9);
    EXPECT_NEAR(a.y, b.y, 1e-9);
    EXPECT_NEAR(a.theta, b.theta, 1e-9);
  }
  EXPECT_EQ(runner.counter("odom_resets"), 1);
}

TEST(PerturbLaserOdom, OdomDelayShiftsStampsAndKeepsOrder) {
  const Log log = makeLog(5);
  auto runner = run({{"odom_delay", 0.3}}, log);
  const auto& out = runner.emitted();
  ASSERT_EQ(out.size(), log.items.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& [scan, m] = log.items[i];
    EXPECT_EQ(out[i].port, scan ? "scan" : "odom");
    EXPECT_EQ(out[i].message->header.stamp, m->header.stamp + (scan ? 0 : fromSeconds(0.3)));
    if (scan) {
      EXPECT_EQ(out[i].message, m);
    }
  }
}

TEST(PerturbLaserOdom, ScanStampJitterIsBounded) {
  const Log log = makeLog(20);
  auto runner = run({{"scan_stamp_jitter", 0.05}}, log);
  const auto scans = runner.outputs(LaserOdomPerturb::kScan);
  ASSERT_EQ(scans.size(), log.scans.size());
  std::set<Time> offsets;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const Time d = scans[i]->header.stamp - log.scans[i]->header.stamp;
    EXPECT_LE(std::abs(d), fromSeconds(0.05));
    offsets.insert(d);
    EXPECT_EQ(scans[i]->ranges, log.scans[i]->ranges);
  }
  EXPECT_GT(offsets.size(), 150u);
  const auto odom = runner.outputs(LaserOdomPerturb::kOdom);
  for (std::size_t i = 0; i < odom.size(); ++i) EXPECT_EQ(odom[i], log.odom[i]);
}

TEST(PerturbLaserOdom, ShuffleIsABoundedRepeatablePermutation) {
  const Log log = makeLog(20);
  const nlohmann::json params = {{"shuffle_window", 0.2}, {"seed", 7}};
  auto runner = run(params, log);
  const auto& out = runner.emitted();
  ASSERT_EQ(out.size(), log.items.size());
  std::map<const Message*, std::size_t> position;  // input index of each message
  for (std::size_t i = 0; i < log.items.size(); ++i) position[log.items[i].second.get()] = i;
  std::set<std::size_t> seen;
  for (const auto& e : out) seen.insert(position.at(e.message.get()));
  EXPECT_EQ(seen.size(), log.items.size());  // a permutation
  std::int64_t inversions = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (std::size_t j = i + 1; j < out.size(); ++j) {
      if (position[out[i].message.get()] < position[out[j].message.get()]) continue;
      ++inversions;
      EXPECT_LE(std::abs(out[i].message->header.stamp - out[j].message->header.stamp),
                fromSeconds(0.2));
    }
  }
  EXPECT_GT(inversions, 0);
  EXPECT_GT(runner.counter("reordered"), 0);
  auto again = run(params, log);
  ASSERT_EQ(again.emitted().size(), out.size());
  bool same = true;
  for (std::size_t i = 0; i < out.size(); ++i) {
    same = same && again.emitted()[i].message == out[i].message;
  }
  EXPECT_TRUE(same);
  auto other = run({{"shuffle_window", 0.2}, {"seed", 8}}, log);
  bool differs = false;
  for (std::size_t i = 0; i < out.size(); ++i) {
    differs = differs || other.emitted()[i].message != out[i].message;
  }
  EXPECT_TRUE(differs);
}

// Per-step increments of a pose sequence.
std::vector<Pose2d> increments(const std::vector<Ptr<msg::Odometry>>& odom) {
  std::vector<Pose2d> out;
  for (std::size_t i = 1; i < odom.size(); ++i) {
    out.push_back(odom[i - 1]->pose.inverse() * odom[i]->pose);
  }
  return out;
}

TEST(PerturbLaserOdom, WheelSlipReintegratesAsADifferentialDrive) {
  const Log circle = makeLog(20, [](double t) {  // radius 1 m, counter-clockwise
    return Pose2d{std::sin(0.3 * t), 1 - std::cos(0.3 * t), normalizeAngle(0.3 * t)};
  });
  auto identity = run({{"wheel_slip", {1.0, 0.3}}}, circle);
  for (std::size_t i = 0; i < circle.items.size(); ++i) {
    EXPECT_EQ(identity.emitted()[i].message, circle.items[i].second);
  }
  // A straight line: the model's right wheel reads 0.9 of the distance, so odometry sees a
  // clockwise curve: ds' = 0.95 ds, dtheta' = -0.1 ds / b per step.
  const Log line = makeLog(20, [](double t) { return Pose2d{0.5 * t, 0.0, 0.0}; });
  auto straight = run({{"wheel_slip", {0.9, 0.5}}}, line);
  const auto line_odom = straight.outputs(LaserOdomPerturb::kOdom);
  ASSERT_EQ(line_odom.size(), line.odom.size());
  EXPECT_EQ(line_odom[0]->pose.x, line.odom[0]->pose.x);
  for (const Pose2d& inc : increments(line_odom)) {
    EXPECT_NEAR(inc.x, 0.95 * 0.025, 1e-10);
    EXPECT_NEAR(inc.y, 0.0, 1e-10);
    EXPECT_NEAR(inc.theta, -0.1 * 0.025 / 0.5, 1e-10);
  }
  // Velocities go through the same model (vx 0.5, wz 0.1: wheels 0.475 and 0.9 * 0.525).
  EXPECT_NEAR(line_odom[0]->vx, (0.475 + 0.4725) / 2, 1e-12);
  EXPECT_NEAR(line_odom[0]->wz, (0.4725 - 0.475) / 0.5, 1e-12);
  // The circle: the counter-clockwise turn reads smaller, by the wheel model's rule.
  auto slipped = run({{"wheel_slip", {0.9, 0.5}}}, circle);
  const auto in = increments(circle.odom),
             out = increments(slipped.outputs(LaserOdomPerturb::kOdom));
  ASSERT_EQ(in.size(), out.size());
  double turned_in = 0, turned_out = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const double l = in[i].x - in[i].theta * 0.25, r = 0.9 * (in[i].x + in[i].theta * 0.25);
    EXPECT_NEAR(out[i].x, (l + r) / 2, 1e-9);
    EXPECT_NEAR(out[i].y, in[i].y, 1e-9);
    EXPECT_NEAR(out[i].theta, (r - l) / 0.5, 1e-9);
    turned_in += in[i].theta;
    turned_out += out[i].theta;
  }
  EXPECT_LT(turned_out, 0.9 * turned_in);
}

TEST(PerturbLaserOdom, KidnapOffsetsLaterOdometryByThePushInTheOdometryFrame) {
  const Log log = makeLog(20, [](double t) { return Pose2d{t, 0.2 * t, normalizeAngle(0.2 * t)}; });
  auto runner = run({{"kidnap", {10.0, 1.0, 0.5}}}, log);
  const auto odom = runner.outputs(LaserOdomPerturb::kOdom);
  ASSERT_EQ(odom.size(), log.odom.size());
  const Time push = log.scans[0]->header.stamp + fromSeconds(10.0);
  std::optional<double> heading;  // of the first reading at or after the push
  int later = 0;
  for (std::size_t i = 0; i < odom.size(); ++i) {
    const Pose2d& p = log.odom[i]->pose;
    if (log.odom[i]->header.stamp < push) {
      EXPECT_EQ(odom[i], log.odom[i]);
      continue;
    }
    if (!heading) heading = p.theta;
    const double c = std::cos(*heading), s = std::sin(*heading);
    EXPECT_NEAR(odom[i]->pose.x, p.x - (c * 1.0 - s * 0.5), 1e-9);
    EXPECT_NEAR(odom[i]->pose.y, p.y - (s * 1.0 + c * 0.5), 1e-9);
    EXPECT_EQ(odom[i]->pose.theta, p.theta);
    ++later;
  }
  EXPECT_EQ(later, 199);  // readings 10.05 s .. 19.95 s
  const auto scans = runner.outputs(LaserOdomPerturb::kScan);
  for (std::size_t i = 0; i < scans.size(); ++i) EXPECT_EQ(scans[i], log.scans[i]);
}

TEST(PerturbLaserOdom, RefusesWhatTheSchemaCannotSay) {
  auto refused = [](const nlohmann::json& params, const std::string& key,
                    StageRunner::Options options = {}) {
    try {
      StageRunner::of<LaserOdomPerturb>(params, std::move(options));
      ADD_FAILURE() << "accepted " << params.dump();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  refused({{"wheel_slip", {0.0, 0.5}}}, "wheel_slip");
  refused({{"wheel_slip", {1.0, -0.5}}}, "wheel_slip");
  refused({{"keep_every_scan", 0}}, "keep_every_scan");
  refused({{"odom_rate", 1.0}}, "odom_rate");
  StageRunner::Options no_odom;
  no_odom.unconnected.insert(LaserOdomPerturb::kOdom.name);
  refused({{"odom_gap", 1.0}}, "odom_gap", no_odom);
  refused({{"kidnap", {3.0, 1.0, 0.0}}}, "kidnap", no_odom);
  EXPECT_NO_THROW(StageRunner::of<LaserOdomPerturb>({{"beam_decimation", 3}}, no_odom));
}

TEST(PerturbLaserOdom, WarnsWhenNoTurnEventFired) {
  const Log log = makeLog(40);  // never turns
  auto runner = run({{"odom_gap", 1.0}}, log);
  EXPECT_EQ(runner.outputs(LaserOdomPerturb::kOdom).size(), log.odom.size());
  ASSERT_EQ(runner.warnings().size(), 1u);
  EXPECT_NE(runner.warnings()[0].find("odom_gap"), std::string::npos);
}

}  // namespace
}  // namespace strata::perturb
