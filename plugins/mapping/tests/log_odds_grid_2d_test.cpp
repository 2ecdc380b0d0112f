// LogOddsGrid2D: eq. (2)-(3) numerically, clamping, one update per round, growth.
#include "log_odds_grid_2d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace strata::mapping {
namespace {

LogOddsGrid2D makeGrid() { return LogOddsGrid2D(LogOddsGrid2D::Options{}); }

// Eq. (3) written out independently of the grid.
double eq3(double l) { return std::exp(l) / (1.0 + std::exp(l)); }

TEST(LogOddsGrid2D, NeverObservedCellsAreUnknown) {
  const LogOddsGrid2D grid = makeGrid();
  EXPECT_TRUE(grid.empty());
  EXPECT_FALSE(grid.known({3, -7}));
  EXPECT_EQ(grid.probability({3, -7}), msg::OccupancyGrid2D::kUnknown);
  EXPECT_EQ(grid.logOdds({3, -7}), 0.f);  // the prior, l0 = 0
  EXPECT_FALSE(grid.obstacle({3, -7}));
}

TEST(LogOddsGrid2D, KHitsFollowEquationsTwoAndThree) {
  LogOddsGrid2D grid = makeGrid();
  const CellIndex c{5, 5};
  for (int k = 1; k <= 4; ++k) {
    grid.beginRound();
    ASSERT_TRUE(grid.updateHit(c));
    // Eq. (2) with l0 = 0: l_k = k * l_occ while below the clamp (4 * 0.85 = 3.4 < 3.5).
    EXPECT_NEAR(grid.logOdds(c), k * 0.85, 1e-5) << k;
    EXPECT_NEAR(grid.probability(c), eq3(k * 0.85), 1e-6) << k;
    EXPECT_TRUE(grid.obstacle(c));
  }
  EXPECT_NEAR(grid.probability(c), 0.967704, 1e-5);  // 4 hits
}

TEST(LogOddsGrid2D, HitsAndMissesAddUp) {
  LogOddsGrid2D grid = makeGrid();
  const CellIndex c{0, 0};
  grid.beginRound();
  grid.updateMiss(c);
  EXPECT_NEAR(grid.probability(c), eq3(-0.4), 1e-6);  // 0.401
  EXPECT_FALSE(grid.obstacle(c));
  grid.beginRound();
  grid.updateHit(c);
  EXPECT_NEAR(grid.logOdds(c), 0.45, 1e-6);
  EXPECT_TRUE(grid.obstacle(c));  // P = 0.61 > 0.5
  grid.beginRound();
  grid.updateMiss(c);
  grid.beginRound();
  grid.updateMiss(c);
  EXPECT_NEAR(grid.logOdds(c), -0.35, 1e-6);
  EXPECT_FALSE(grid.obstacle(c));
}

TEST(LogOddsGrid2D, LogOddsAreClamped) {
  LogOddsGrid2D::Options o;
  o.l_min = -1.0f;
  o.l_max = 2.0f;
  LogOddsGrid2D grid(o);
  const CellIndex c{1, 2};
  for (int i = 0; i < 10; ++i) {
    grid.beginRound();
    grid.updateHit(c);
  }
  EXPECT_FLOAT_EQ(grid.logOdds(c), 2.0f);
  EXPECT_NEAR(grid.probability(c), eq3(2.0), 1e-6);
  // Clamping lets the cell turn free after few misses: 2.0 - 6 * 0.4 < 0.
  for (int i = 0; i < 6; ++i) {
    grid.beginRound();
    grid.updateMiss(c);
  }
  EXPECT_NEAR(grid.logOdds(c), -0.4, 1e-5);
  for (int i = 0; i < 10; ++i) {
    grid.beginRound();
    grid.updateMiss(c);
  }
  EXPECT_FLOAT_EQ(grid.logOdds(c), -1.0f);
}

TEST(LogOddsGrid2D, OneUpdatePerRoundFirstWins) {
  LogOddsGrid2D grid = makeGrid();
  const CellIndex c{-4, 9};
  grid.beginRound();
  EXPECT_TRUE(grid.updateHit(c));
  EXPECT_FALSE(grid.updateMiss(c));
  EXPECT_FALSE(grid.updateHit(c));
  EXPECT_NEAR(grid.logOdds(c), 0.85, 1e-6);
  grid.beginRound();
  EXPECT_TRUE(grid.updateMiss(c));
  EXPECT_NEAR(grid.logOdds(c), 0.45, 1e-6);
}

TEST(LogOddsGrid2D, GrowthKeepsCellsAtTheirWorldCoordinates) {
  LogOddsGrid2D grid = makeGrid();
  grid.beginRound();
  const CellIndex a = grid.cellAt(1.01, 2.01), b = grid.cellAt(-0.51, 0.26);
  EXPECT_EQ(a, (CellIndex{20, 40}));
  EXPECT_EQ(b, (CellIndex{-11, 5}));
  grid.updateHit(a);
  grid.updateMiss(b);
  const int w0 = grid.storageWidth(), h0 = grid.storageHeight();
  // Far away in every direction.
  grid.updateHit(grid.cellAt(-150.0, 80.0));
  grid.updateHit(grid.cellAt(120.0, -90.0));
  EXPECT_GT(grid.storageWidth(), w0);
  EXPECT_GT(grid.storageHeight(), h0);
  EXPECT_EQ(grid.cellAt(1.01, 2.01), a);
  EXPECT_NEAR(grid.logOdds(a), 0.85, 1e-6);
  EXPECT_NEAR(grid.logOdds(b), -0.4, 1e-6);
  EXPECT_TRUE(grid.obstacle(grid.cellAt(-150.0, 80.0)));
  EXPECT_NEAR(grid.cellCorner(a).x(), 1.0, 1e-12);
  EXPECT_NEAR(grid.cellCorner(a).y(), 2.0, 1e-12);
  // Everything between stays unknown.
  EXPECT_FALSE(grid.known(grid.cellAt(50.0, 0.0)));
}

TEST(LogOddsGrid2D, GrowthIsGeometric) {
  // Exploring 5,000 cells in a line must regrow the storage only O(log n) times.
  LogOddsGrid2D grid = makeGrid();
  std::set<int> widths;
  for (int i = 0; i < 5000; ++i) {
    grid.beginRound();
    grid.updateMiss({i, 0});
    widths.insert(grid.storageWidth());
  }
  EXPECT_LE(widths.size(), 8u);
  EXPECT_LE(grid.storageWidth(), 2 * 5000);
  for (int i = 0; i < 5000; i += 499) EXPECT_NEAR(grid.logOdds({i, 0}), -0.4, 1e-6);
}

TEST(LogOddsGrid2D, MessageIsCroppedToObservedCells) {
  LogOddsGrid2D grid = makeGrid();
  grid.beginRound();
  grid.updateHit({-3, 2});
  grid.updateMiss({4, 5});
  const auto m = grid.toMessage();
  EXPECT_EQ(m->width, 8u);
  EXPECT_EQ(m->height, 4u);
  EXPECT_DOUBLE_EQ(m->resolution, 0.05);
  EXPECT_NEAR(m->origin.x, -0.15, 1e-12);
  EXPECT_NEAR(m->origin.y, 0.10, 1e-12);
  ASSERT_EQ(m->probability.size(), 32u);
  EXPECT_NEAR(m->at(0, 0), eq3(0.85), 1e-6);  // row 0 is the lowest y
  EXPECT_NEAR(m->at(7, 3), eq3(-0.4), 1e-6);
  EXPECT_EQ(m->at(1, 0), msg::OccupancyGrid2D::kUnknown);
  EXPECT_FALSE(m->known(7, 0));

  const auto empty = makeGrid().toMessage();
  EXPECT_EQ(empty->width, 0u);
  EXPECT_TRUE(empty->probability.empty());
}

TEST(LogOddsGrid2D, RejectsBadOptions) {
  LogOddsGrid2D::Options o;
  o.l_occ = -0.1f;
  EXPECT_THROW(LogOddsGrid2D{o}, std::invalid_argument);
  o = {};
  o.l_free = 0.2f;
  EXPECT_THROW(LogOddsGrid2D{o}, std::invalid_argument);
  o = {};
  o.resolution = 0.0;
  EXPECT_THROW(LogOddsGrid2D{o}, std::invalid_argument);
}

}  // namespace
}  // namespace strata::mapping
