#include "board_laser.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "calib_test_util.h"

namespace strata::calib {
namespace {

using test::boardChord;
using test::makeScan;
using test::Segment2;

constexpr double kDeg = M_PI / 180;

// Half the spacing of neighbouring beams on the board at point p: the largest error that an
// edge put between the last beam on the board and the first beyond it can have along the board.
double halfBeamSpacing(const Eigen::Vector2d& p, const Segment2& board, double step) {
  const Eigen::Vector2d along = (board.left - board.right).normalized();
  const Eigen::Vector2d normal(-along.y(), along.x());
  const double cos_incidence = std::abs(normal.dot(p.normalized()));
  return 0.5 * p.norm() * step / cos_incidence;
}

TEST(BoardLaser, FindsTheBoardsEdgesInFrontOfAFarBackground) {
  // A 0.5 deg scanner (the paper's SICK S200), 1 cm range noise, a 0.6 m chord at 2 m turned by
  // up to 30 deg. Each end's error has two parts: along the board, the beam spacing (the edge
  // lies somewhere between two beams: at most half a spacing, 8.7 mm at 2 m facing the laser,
  // plus the across error's share tan(incidence)); across the board, the fitted line's error
  // at its end, 2 sigma cos(incidence) / sqrt(n) for n beams (1 sigma; 3.5 mm for 33 beams).
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> bearing(-10 * kDeg, 10 * kDeg), yaw(-30 * kDeg, 30 * kDeg);
  double worst = 0, worst_along_excess = -1, across_sq = 0, worst_across_ratio = 0;
  int ends = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const double b = bearing(rng), y = yaw(rng);
    const Segment2 board = boardChord(2.0, b, y, 0.6);
    const msg::LaserScan scan = makeScan({board}, 6.0, 0.01, rng);
    std::string why;
    const auto seg = extractBoardSegment(scan, {}, &why);
    ASSERT_TRUE(seg) << why;
    EXPECT_TRUE(why.empty());
    const Eigen::Vector2d along = (board.left - board.right).normalized();
    const Eigen::Vector2d across(-along.y(), along.x());
    const double sigma_end = 2 * 0.01 * std::cos(y) / std::sqrt(seg->points);
    for (const auto& [est, truth] :
         {std::pair{seg->e, board.left}, std::pair{seg->f, board.right}}) {
      const double ea = std::abs((est - truth).dot(along)),
                   ec = std::abs((est - truth).dot(across));
      const double along_bound =
          halfBeamSpacing(truth, board, 0.5 * kDeg) + 3 * sigma_end * std::abs(std::tan(y));
      EXPECT_LT(ea, along_bound + 1e-4) << "trial " << trial;
      EXPECT_LT(ec, 3 * sigma_end) << "trial " << trial;
      worst = std::max(worst, (est - truth).norm());
      worst_along_excess =
          std::max(worst_along_excess, ea - halfBeamSpacing(truth, board, 0.5 * kDeg));
      worst_across_ratio = std::max(worst_across_ratio, ec / sigma_end);
      across_sq += ec * ec;
      ++ends;
    }
    EXPECT_GT(seg->e.y() - seg->f.y(), 0.3) << "E is the left end";
    EXPECT_NEAR(seg->length, 0.6, 0.03);
    EXPECT_NEAR(seg->residual, 0.01 * std::cos(y), 0.003) << "trial " << trial;
    EXPECT_GE(seg->points, 25);
  }
  std::printf(
      "0.5 deg scan, board at 2 m, 1 cm noise: worst |E - E_true| %.1f mm; along the board "
      "at most %.1f mm beyond half the beam spacing; across it %.1f mm RMS, at most %.1f "
      "predicted sigmas\n",
      worst * 1e3, worst_along_excess * 1e3, std::sqrt(across_sq / ends) * 1e3, worst_across_ratio);
}

TEST(BoardLaser, MidBearingEdgesAreUnbiasedAndLastPointEdgesFallShort) {
  // Over random placements, the signed error along the board (positive: outside the board):
  // the mid-bearing edge averages out; the last beam on the board is half a spacing inside.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> bearing(-10 * kDeg, 10 * kDeg), yaw(-20 * kDeg, 20 * kDeg);
  BoardLaserOptions last;
  last.edge = EdgeEstimate::kLastPoint;
  double mid_sum = 0, last_sum = 0, spacing = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    const Segment2 board = boardChord(2.0, bearing(rng), yaw(rng), 0.6);
    const msg::LaserScan scan = makeScan({board}, 6.0, 0.005, rng);
    const auto m = extractBoardSegment(scan, {});
    const auto l = extractBoardSegment(scan, last);
    ASSERT_TRUE(m && l);
    const Eigen::Vector2d along = (board.left - board.right).normalized();
    mid_sum += (m->e - board.left).dot(along) - (m->f - board.right).dot(along);
    last_sum += (l->e - board.left).dot(along) - (l->f - board.right).dot(along);
    spacing += halfBeamSpacing(board.left, board, 0.5 * kDeg) +
               halfBeamSpacing(board.right, board, 0.5 * kDeg);
  }
  const double mid_bias = mid_sum / (2 * trials), last_bias = last_sum / (2 * trials);
  const double half_spacing = spacing / (2 * trials);
  std::printf(
      "mean outward error per end: mid-bearing %.2f mm, last point %.2f mm (half a beam "
      "spacing: %.2f mm)\n",
      mid_bias * 1e3, last_bias * 1e3, half_spacing * 1e3);
  EXPECT_LT(std::abs(mid_bias), 1.0e-3);
  EXPECT_NEAR(last_bias, -half_spacing, 1.5e-3);
}

TEST(BoardLaser, FinerScansGiveMillimetreEdges) {
  // At 0.1 deg steps half the beam spacing at 2 m is 1.7 mm and the line's end is known to
  // 2 sigma / sqrt(n) = 1.5 mm (n = 172 beams, sigma 1 cm): each end within 1.7 + 3 x 1.5 mm.
  std::mt19937 rng(9);
  const Segment2 board = boardChord(2.0, 3 * kDeg, 0.0, 0.6);
  double worst = 0;
  for (int t = 0; t < 20; ++t) {
    const msg::LaserScan scan = makeScan({board}, 6.0, 0.01, rng, 0.1 * kDeg);
    BoardLaserOptions o;
    o.min_points = 30;
    const auto seg = extractBoardSegment(scan, o);
    ASSERT_TRUE(seg);
    const double bound =
        halfBeamSpacing(board.left, board, 0.1 * kDeg) + 3 * 2 * 0.01 / std::sqrt(seg->points);
    EXPECT_LT((seg->e - board.left).norm(), bound);
    EXPECT_LT((seg->f - board.right).norm(), bound);
    worst = std::max({worst, (seg->e - board.left).norm(), (seg->f - board.right).norm()});
  }
  std::printf("0.1 deg scan, 1 cm noise: worst |E - E_true| %.2f mm over 20 scans\n", worst * 1e3);
}

TEST(BoardLaser, TakesTheNearestBoardAndIgnoresClutterBehindIt) {
  std::mt19937 rng(21);
  const Segment2 board = boardChord(1.5, -5 * kDeg, 0.0, 0.5);
  const Segment2 behind = boardChord(3.0, 10 * kDeg, 0.0, 0.8);
  const msg::LaserScan scan = makeScan({board, behind}, 6.0, 0.005, rng);
  const auto seg = extractBoardSegment(scan, {});
  ASSERT_TRUE(seg);
  EXPECT_LT((seg->e - board.left).norm(), 0.01);
  EXPECT_LT((seg->f - board.right).norm(), 0.01);
}

TEST(BoardLaser, SaysWhyThereIsNoBoard) {
  std::mt19937 rng(1);
  std::string why;
  // Only the room's wall, 6 m away: outside the range window.
  EXPECT_FALSE(extractBoardSegment(makeScan({}, 6.0, 0.01, rng), {}, &why));
  EXPECT_EQ(why,
            "no segment within the range window [0.3, 5] m and the bearing window [-60, 60] "
            "deg");
  // Nothing at all (max-range misses).
  EXPECT_FALSE(extractBoardSegment(makeScan({}, 0.0, 0.01, rng), {}, &why));
  EXPECT_NE(why.find("no segment within the range window"), std::string::npos) << why;
  // A board 6 cm wide at 2 m: 3 or 4 beams.
  EXPECT_FALSE(
      extractBoardSegment(makeScan({boardChord(2.0, 0.0, 0.0, 0.06)}, 6.0, 0.01, rng), {}, &why));
  EXPECT_TRUE(why.find("has 3 points, need 10") != std::string::npos ||
              why.find("has 4 points, need 10") != std::string::npos)
      << why;
  EXPECT_EQ(why.rfind("the nearest segment (2.00 m, bearing", 0), 0u) << why;
  // A board 2 m wide: too long.
  EXPECT_FALSE(
      extractBoardSegment(makeScan({boardChord(2.0, 0.0, 0.0, 2.0)}, 6.0, 0.01, rng), {}, &why));
  EXPECT_NE(why.find("m long, expected 0.1 to 1.5 m"), std::string::npos) << why;
  // A post in front of the board's left end hides the edge.
  const Segment2 board = boardChord(2.0, 0.0, 0.0, 0.6);
  const Segment2 post = boardChord(1.0, std::atan2(0.3, 2.0) + 0.5 * kDeg, 0.0, 0.04);
  EXPECT_FALSE(extractBoardSegment(makeScan({board, post}, 6.0, 0.005, rng), {}, &why));
  EXPECT_NE(why.find("occluded at its left end"), std::string::npos) << why;
}

TEST(BoardLaser, RefusesBadScansAndOptions) {
  std::string why;
  EXPECT_FALSE(extractBoardSegment(msg::LaserScan{}, {}, &why));
  EXPECT_EQ(why, "the scan has no beams");
  BoardLaserOptions o;
  o.min_points = 1;
  std::mt19937 rng(1);
  EXPECT_FALSE(extractBoardSegment(makeScan({}, 6.0, 0.01, rng), o, &why));
  EXPECT_EQ(why, "options: min_points must be at least 2");
}

TEST(BoardLaser, HandlesClockwiseScans) {
  // A scan listed from left to right (negative increment): E is still the left end.
  std::mt19937 rng(4);
  const Segment2 board = boardChord(2.0, 5 * kDeg, 10 * kDeg, 0.6);
  msg::LaserScan scan = makeScan({board}, 6.0, 0.005, rng);
  std::reverse(scan.ranges.begin(), scan.ranges.end());
  scan.angle_min = -scan.angle_min;
  scan.angle_increment = -scan.angle_increment;
  const auto seg = extractBoardSegment(scan, {});
  ASSERT_TRUE(seg);
  EXPECT_LT((seg->e - board.left).norm(), 0.012);
  EXPECT_LT((seg->f - board.right).norm(), 0.012);
}

}  // namespace
}  // namespace strata::calib
