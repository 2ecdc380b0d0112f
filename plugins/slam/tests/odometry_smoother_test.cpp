// OdometrySmoother on its own: late stamps smoothed along the path, standing still kept exact,
// a turn in place still turning, constant acceleration unbiased between scans, and no fit
// across an odometry jump.
#include "odometry_smoother.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace strata::slam {
namespace {

constexpr std::array<double, 4> kJump = {1.0, 2.0, 1.0, 3.0};  // the stages' odometry_jump

Time at(double seconds) { return static_cast<Time>(std::llround(seconds * 1e9)); }

// 1 m/s along x, sampled every 0.1 s, each sample stamped late by 0-0.15 s (as MIT CSAIL's
// FLASER odometry is): the increments between lookups 0.2 s apart follow the true 0.2 m far
// more closely smoothed than interpolated at the stamps.
TEST(OdometrySmoother, LateStampsAreSmoothedAlongThePath) {
  OdometrySmoother smoother(at(0.6), kJump);
  std::vector<std::pair<Time, Pose2d>> raw;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> lag(0.0, 0.15);
  Time last = 0;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.1 * i;
    const Time stamp = std::max(last + 1, at(t + lag(rng)));
    last = stamp;
    smoother.add(stamp, Pose2d{t, 0.0, 0.0});
    raw.emplace_back(stamp, Pose2d{t, 0.0, 0.0});
  }
  auto interpolated = [&](Time t) {
    std::size_t i = 1;
    while (raw[i].first < t) ++i;
    const double u = static_cast<double>(t - raw[i - 1].first) /
                     static_cast<double>(raw[i].first - raw[i - 1].first);
    return interpolate(raw[i - 1].second, raw[i].second, u);
  };
  double worst_smoothed = 0.0, worst_raw = 0.0;
  for (double t = 2.0; t < 17.0; t += 0.2) {
    const double smoothed = smoother.at(at(t + 0.2)).x - smoother.at(at(t)).x;
    const double stamped = interpolated(at(t + 0.2)).x - interpolated(at(t)).x;
    worst_smoothed = std::max(worst_smoothed, std::abs(smoothed - 0.2));
    worst_raw = std::max(worst_raw, std::abs(stamped - 0.2));
  }
  std::printf("late stamps: worst increment error %.4f m smoothed, %.4f m at the stamps\n",
              worst_smoothed, worst_raw);
  EXPECT_GT(worst_raw, 0.05);
  EXPECT_LT(worst_smoothed, 0.02);
  EXPECT_LT(worst_smoothed, worst_raw / 3.0);
}

// A robot standing still reads the same pose: looked up anywhere in the stop, the smoother gives
// that pose bit for bit (the stages' stale rule compares bits), also near the stop's ends.
TEST(OdometrySmoother, StandingStillIsExactlyStill) {
  OdometrySmoother smoother(at(0.6), kJump);
  const Pose2d stop{2.0, 1.0, 0.5};
  for (int i = 0; i <= 40; ++i) smoother.add(at(0.1 * i), stop);
  for (int i = 0; i <= 40; ++i) {
    const Pose2d p = smoother.at(at(0.1 * i + 0.05 * (i % 2)));
    EXPECT_EQ(p.x, stop.x);
    EXPECT_EQ(p.y, stop.y);
    EXPECT_EQ(p.theta, stop.theta);
  }
}

// Turning in place (no distance driven): the turn counts as path, so the heading moves on
// and the position stays put.
TEST(OdometrySmoother, ATurnInPlaceStillTurns) {
  OdometrySmoother smoother(at(0.6), kJump);
  for (int i = 0; i <= 40; ++i) smoother.add(at(0.1 * i), Pose2d{1.0, -1.0, 0.05 * i});
  double previous = smoother.at(at(1.0)).theta;
  for (int i = 11; i <= 30; ++i) {
    const Pose2d p = smoother.at(at(0.1 * i));
    EXPECT_DOUBLE_EQ(p.x, 1.0);
    EXPECT_DOUBLE_EQ(p.y, -1.0);
    EXPECT_NEAR(p.theta, 0.05 * i, 1e-9);
    EXPECT_GT(p.theta, previous);
    previous = p.theta;
  }
}

// Constant acceleration (0.5 m/s^2 from rest, samples on time): the fitted length trails the
// truth by about a w^2 / 6 everywhere alike, so the motion between two scans is unbiased.
TEST(OdometrySmoother, ConstantAccelerationLeavesTheMotionBetweenScansUnbiased) {
  OdometrySmoother smoother(at(0.6), kJump);
  const double a = 0.5;
  for (int i = 0; i <= 100; ++i) {
    const double t = 0.05 * i;
    smoother.add(at(t), Pose2d{0.5 * a * t * t, 0.0, 0.0});
  }
  for (double t = 1.0; t < 4.0; t += 0.2) {
    const double moved = smoother.at(at(t + 0.2)).x - smoother.at(at(t)).x;
    const double truth = 0.5 * a * ((t + 0.2) * (t + 0.2) - t * t);
    EXPECT_NEAR(moved, truth, 1e-3) << "at " << t;
    EXPECT_NEAR(smoother.at(at(t)).x, 0.5 * a * t * t, 0.04) << "at " << t;
  }
}

// An odometry reset (a jump of 50 m between two samples): no fit crosses it, so every lookup
// before it stays on the old piece of path and every one after it on the new.
TEST(OdometrySmoother, NoFitCrossesAnOdometryJump) {
  OdometrySmoother smoother(at(0.6), kJump);
  for (int i = 0; i < 40; ++i) {
    const double t = 0.1 * i;
    smoother.add(at(t), Pose2d{i < 20 ? 0.3 * t : 50.0 + 0.3 * t, 0.0, 0.0});
  }
  for (int i = 0; i < 40; ++i) {
    const double t = 0.1 * i;
    const double x = smoother.at(at(t)).x;
    if (i < 20) {
      EXPECT_NEAR(x, 0.3 * t, 1e-9) << "at " << t;
    } else {
      EXPECT_NEAR(x, 50.0 + 0.3 * t, 1e-9) << "at " << t;
    }
  }
}

}  // namespace
}  // namespace strata::slam
