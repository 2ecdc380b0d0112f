// Each matcher recovers a known pose offset on ray-cast scans of a synthetic room, from a
// perturbed odometry seed, to 1 cm and 0.5 deg; and says when a scan does not fit.
#include <gtest/gtest.h>

#include <algorithm>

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

// A sparse laser (45 beams over 180 deg: Intel's beams one in four) in a room twice the size
// of the others (20 m x 14 m): the points are 0.2-0.6 m apart on the walls. The scan is taken
// turned by half a beam spacing from the map's keyframe, so that every beam lands between two
// of the map's: each point's final correspondence gate must span the beam spacing at its range
// (beam_spacing): under the fixed 0.15 m gate too few points find their counterpart, and ICP
// settles 0.2 m off.
// Points without a normal of their own (too few neighbours among their beams) take one from the
// map's points around them.
TEST(IcpMatcher, MatchesASparseScan) {
  std::vector<Segment> world = roomWorld();
  for (auto& w : world) {
    w.a *= 2.0;
    w.b *= 2.0;
  }
  constexpr int kBeams = 45;
  const double spacing = M_PI / (kBeams - 1);
  LocalMapOptions o;
  o.margin = 1.0;
  LocalMap2D map(o);
  const Pose2d key{0.0, -1.0, 0.0};
  const Points2d key_points = scanToPoints(castScan(world, key, kBeams, M_PI, 30.0, 0.005, 10), {});
  const Points2d normals = estimateNormals(key_points, 0.3, 3);
  const auto own = std::count_if(normals.begin(), normals.end(),
                                 [](const Eigen::Vector2d& n) { return !n.isZero(); });
  map.insert(key, key_points, normals);
  const PointGrid2D& grid = map.pointGrid();
  EXPECT_GT(static_cast<long>(grid.points().size()), own);
  const Pose2d truth{0.05, -0.97, 0.5 * spacing};
  const Points2d pts =
      voxelFilter(scanToPoints(castScan(world, truth, kBeams, M_PI, 30.0, 0.005, 99), {}), 0.05);
  const MotionPrior prior{truth * Pose2d{0.04, -0.03, 1 * kDeg}, 0.3, 0.3};
  const MatchResult m = IcpMatcher().match(pts, prior, grid, map.mapNormals(), spacing);
  ASSERT_TRUE(m.ok) << m.failure;
  EXPECT_NEAR(m.pose.x, truth.x, 0.02);
  EXPECT_NEAR(m.pose.y, truth.y, 0.02);
  EXPECT_NEAR(normalizeAngle(m.pose.theta - truth.theta), 0.0, 0.5 * kDeg);
  // The fixed gate: rejected, or (here) 0.2 m off.
  const MatchResult fixed_gate = IcpMatcher().match(pts, prior, grid, map.mapNormals());
  EXPECT_TRUE(!fixed_gate.ok ||
              std::hypot(fixed_gate.pose.x - truth.x, fixed_gate.pose.y - truth.y) > 0.05)
      << fixed_gate.pose.x << " " << fixed_gate.pose.y;
  std::printf("45 beams: %zu points, %ld with their own normal, %zu in the map\n",
              key_points.size(), static_cast<long>(own), grid.points().size());
}

}  // namespace
}  // namespace strata::slam
