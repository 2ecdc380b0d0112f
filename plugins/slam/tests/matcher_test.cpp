// Each matcher recovers a known pose offset on ray-cast scans of a synthetic room, from a
// perturbed odometry seed, to 1 cm and 0.5 deg; and says when a scan does not fit.
#include <gtest/gtest.h>

#include "correlative_matcher.h"
#include "icp_matcher.h"
#include "local_map_2d.h"
#include "slam_test_util.h"

namespace strata::slam {
namespace {

using namespace strata::slam::testing;

constexpr double kDeg = M_PI / 180.0;

// A local map of three scans taken at known poses in the room.
LocalMap2D roomMap(const std::vector<Segment>& world, double noise) {
  LocalMapOptions o;
  o.margin = 1.0;
  LocalMap2D map(o);
  const Pose2d poses[] = {{0.0, -1.0, 0.0}, {0.5, -1.2, 0.3}, {-0.5, -0.8, -0.4}};
  unsigned seed = 10;
  for (const auto& pose : poses) {
    const msg::LaserScan scan = castScan(world, pose, 361, M_PI, 30.0, noise, seed++);
    const Points2d pts = scanToPoints(scan, {});
    map.insert(pose, pts, estimateNormals(pts, 0.3, 3));
  }
  return map;
}

struct Case {
  Pose2d truth;
  Pose2d seed_error;  // prediction = truth * seed_error
};

class MatcherTest : public ::testing::TestWithParam<Case> {};

TEST_P(MatcherTest, CorrelativeRecoversOffset) {
  const auto world = roomWorld();
  LocalMap2D map = roomMap(world, 0.005);
  const Case c = GetParam();
  const Points2d pts =
      voxelFilter(scanToPoints(castScan(world, c.truth, 361, M_PI, 30.0, 0.005, 99), {}), 0.05);
  MotionPrior prior{c.truth * c.seed_error, 0.3, 0.3};
  const MatchResult m = CorrelativeMatcher().match(pts, prior, map.field());
  ASSERT_TRUE(m.ok) << m.failure;
  EXPECT_NEAR(m.pose.x, c.truth.x, 0.01);
  EXPECT_NEAR(m.pose.y, c.truth.y, 0.01);
  EXPECT_NEAR(normalizeAngle(m.pose.theta - c.truth.theta), 0.0, 0.5 * kDeg);
  EXPECT_GT(m.covariance[0], 0.0);
}

TEST_P(MatcherTest, IcpRecoversOffset) {
  const auto world = roomWorld();
  LocalMap2D map = roomMap(world, 0.005);
  const Case c = GetParam();
  const Points2d pts =
      voxelFilter(scanToPoints(castScan(world, c.truth, 361, M_PI, 30.0, 0.005, 99), {}), 0.05);
  MotionPrior prior{c.truth * c.seed_error, 0.3, 0.3};
  const MatchResult m = IcpMatcher().match(pts, prior, map.pointGrid(), map.mapNormals());
  ASSERT_TRUE(m.ok) << m.failure;
  EXPECT_NEAR(m.pose.x, c.truth.x, 0.01);
  EXPECT_NEAR(m.pose.y, c.truth.y, 0.01);
  EXPECT_NEAR(normalizeAngle(m.pose.theta - c.truth.theta), 0.0, 0.5 * kDeg);
  EXPECT_GT(m.covariance[0], 0.0);
}

INSTANTIATE_TEST_SUITE_P(Offsets, MatcherTest,
                         ::testing::Values(Case{{0.2, -0.9, 0.1}, {0.15, -0.1, 5 * kDeg}},
                                           Case{{-0.3, -1.1, -0.2}, {-0.12, 0.18, -8 * kDeg}},
                                           Case{{0.0, -1.0, 0.0}, {0.0, 0.0, 0.0}},
                                           Case{{0.6, -0.6, 0.5}, {0.2, 0.05, 3 * kDeg}}));

TEST(CorrelativeMatcher, RejectsAScanThatFitsNowhere) {
  const auto world = roomWorld();
  LocalMap2D map = roomMap(world, 0.0);
  // A scan of another world: a lone circle of points 2 m around the robot.
  Points2d pts;
  for (int i = 0; i < 100; ++i) {
    pts.emplace_back(2.0 * std::cos(i * 0.0628), 2.0 * std::sin(i * 0.0628));
  }
  const MatchResult m = CorrelativeMatcher().match(pts, {{0.0, 0.5, 0.0}, 0.3, 0.3}, map.field());
  EXPECT_FALSE(m.ok);
  EXPECT_EQ(m.failure, "score below min_score");
  EXPECT_DOUBLE_EQ(m.pose.y, 0.5);  // the prediction
}

TEST(IcpMatcher, RejectsAScanThatFitsNowhere) {
  const auto world = roomWorld();
  LocalMap2D map = roomMap(world, 0.0);
  Points2d pts;
  for (int i = 0; i < 100; ++i) {
    pts.emplace_back(2.0 * std::cos(i * 0.0628), 2.0 * std::sin(i * 0.0628));
  }
  const MatchResult m =
      IcpMatcher().match(pts, {{0.0, 0.5, 0.0}, 0.3, 0.3}, map.pointGrid(), map.mapNormals());
  EXPECT_FALSE(m.ok);
  EXPECT_DOUBLE_EQ(m.pose.y, 0.5);
}

// The motion-prior gate: a match that lands 5 sigma_xy from the prediction is rejected (the
// stage then falls back to the prediction); without the gate the same scan is accepted there.
TEST(IcpMatcher, RejectsAMatchOutsideTheMotionPrior) {
  const auto world = roomWorld();
  LocalMap2D map = roomMap(world, 0.005);
  const Pose2d truth{0.2, -0.9, 0.1};
  const Points2d pts =
      voxelFilter(scanToPoints(castScan(world, truth, 361, M_PI, 30.0, 0.005, 99), {}), 0.05);
  const MotionPrior prior{truth * Pose2d{0.25, 0.0, 0.0}, 0.05, 0.3};
  IcpOptions off;
  off.max_prior_sigmas = 0.0;
  const MatchResult free = IcpMatcher(off).match(pts, prior, map.pointGrid(), map.mapNormals());
  ASSERT_TRUE(free.ok) << free.failure;
  EXPECT_NEAR(free.pose.x, truth.x, 0.02);
  EXPECT_NEAR(free.pose.y, truth.y, 0.02);
  const MatchResult gated = IcpMatcher().match(pts, prior, map.pointGrid(), map.mapNormals());
  EXPECT_FALSE(gated.ok);
  EXPECT_EQ(gated.failure, "pose outside the motion prior");
  EXPECT_DOUBLE_EQ(gated.pose.x, prior.prediction.x);
}

}  // namespace
}  // namespace strata::slam
