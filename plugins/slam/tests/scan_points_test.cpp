#include "scan_points.h"

#include <gtest/gtest.h>

#include <random>

#include <cmath>
#include <limits>

#include "point_grid_2d.h"

namespace strata::slam {
namespace {

msg::LaserScan threeBeams() {
  msg::LaserScan s;
  s.angle_min = -M_PI / 2;
  s.angle_increment = M_PI / 2;
  s.range_min = 0.05f;
  s.range_max = 10.f;
  s.ranges = {1.f, 2.f, 3.f};
  return s;
}

TEST(ScanToPoints, PlacesBeamsInTheBaseFrameThroughLaserPose) {
  ScanPointsOptions o;
  o.laser_pose = {0.5, 0.0, M_PI / 2};  // laser 0.5 m ahead, looking left
  const Points2d p = scanToPoints(threeBeams(), o);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_NEAR(p[0].x(), 1.5, 1e-6);  // beam at -90 deg of a laser facing +y points along +x
  EXPECT_NEAR(p[0].y(), 0.0, 1e-6);
  EXPECT_NEAR(p[1].x(), 0.5, 1e-6);
  EXPECT_NEAR(p[1].y(), 2.0, 1e-6);
  EXPECT_NEAR(p[2].x(), -2.5, 1e-6);
}

TEST(ScanToPoints, DropsInvalidMaxRangeAndOutOfWindowBeams) {
  msg::LaserScan s = threeBeams();
  s.ranges = {std::numeric_limits<float>::quiet_NaN(), 10.f, 0.f};
  EXPECT_TRUE(scanToPoints(s, {}).empty());
  s.ranges = {0.2f, 5.f, 9.f};
  ScanPointsOptions o;
  o.min_range = 0.3;
  o.max_range = 8.0;
  const Points2d p = scanToPoints(s, o);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NEAR(p[0].x(), 5.0, 1e-6);
}

TEST(EstimateNormals, LineGetsItsNormalCornerAndGapsGetNone) {
  Points2d pts;
  for (int i = 0; i < 10; ++i) pts.emplace_back(1.0, -0.5 + 0.1 * i);  // a wall x = 1
  pts.emplace_back(5.0, 5.0);                                          // a lone point
  const Points2d n = estimateNormals(pts, 0.3, 3);
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(std::abs(n[i].x()), 1.0, 1e-9) << i;
    EXPECT_NEAR(n[i].y(), 0.0, 1e-9) << i;
  }
  EXPECT_TRUE(n[10].isZero());
}

TEST(VoxelFilter, KeepsOneCentroidPerCell) {
  const Points2d pts = {{0.01, 0.01}, {0.03, 0.03}, {0.51, 0.0}};
  const Points2d out = voxelFilter(pts, 0.1);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0].x(), 0.02, 1e-12);
  EXPECT_NEAR(out[1].x(), 0.51, 1e-12);
}

TEST(PointGrid2D, FindsTheNearestWithinTheGate) {
  PointGrid2D g;
  g.build({{0.0, 0.0}, {1.0, 0.0}, {0.3, 0.0}}, 0.5);
  EXPECT_EQ(g.nearest({0.2, 0.0}, 0.5), 2);
  EXPECT_EQ(g.nearest({0.9, 0.1}, 0.5), 1);
  EXPECT_EQ(g.nearest({0.55, 0.0}, 0.3), 2);
  EXPECT_EQ(g.nearest({0.65, 0.0}, 0.3), -1);  // 0.35 from both neighbours
  EXPECT_EQ(g.nearest({3.0, 3.0}, 0.5), -1);
}

// The ring search stops early; it must still return what a brute-force search returns, for
// gates smaller and larger than a bucket and for queries outside the grid.
TEST(PointGrid2D, RingSearchEqualsBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Points2d pts(500);
  for (auto& p : pts) p = {u(rng), 0.5 * u(rng)};
  PointGrid2D g;
  g.build(pts, 0.1);
  int found = 0;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector2d q(1.3 * u(rng), 0.8 * u(rng));
    const double gate = i % 3 == 0 ? 0.03 : i % 3 == 1 ? 0.25 : 0.7;
    int expected = -1;
    double best = gate * gate;
    for (int k = 0; k < static_cast<int>(pts.size()); ++k) {
      const double d2 = (pts[k] - q).squaredNorm();
      if (d2 < best) {
        best = d2;
        expected = k;
      }
    }
    ASSERT_EQ(g.nearest(q, gate), expected) << "query " << q.transpose() << " gate " << gate;
    found += expected >= 0;
  }
  EXPECT_GT(found, 1000);  // the queries are not all misses
}

}  // namespace
}  // namespace strata::slam
