// Ray traversal and scan insertion: free cells along a beam, the occupied end cell, hits winning
// over misses, invalid beams, max-range misses.
#include "laser_scan_inserter_2d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <utility>
#include <vector>

namespace strata::mapping {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

msg::LaserScan makeScan(std::vector<float> ranges, float angle_min = 0.f, float increment = 0.f,
                        float range_max = 10.f) {
  msg::LaserScan s;
  s.angle_min = angle_min;
  s.angle_increment = increment;
  s.range_min = 0.1f;
  s.range_max = range_max;
  s.ranges = std::move(ranges);
  return s;
}

std::vector<CellIndex> traverse(const LogOddsGrid2D& grid, Eigen::Vector2d a, Eigen::Vector2d b) {
  std::vector<CellIndex> cells;
  traverseRay(grid, a, b, [&](CellIndex c) { cells.push_back(c); });
  return cells;
}

std::size_t knownCells(const LogOddsGrid2D& grid) {
  if (grid.empty()) return 0;
  std::size_t n = 0;
  for (int y = grid.knownMin().y; y <= grid.knownMax().y; ++y) {
    for (int x = grid.knownMin().x; x <= grid.knownMax().x; ++x) n += grid.known({x, y});
  }
  return n;
}

TEST(TraverseRay, AxisAlignedRayVisitsEveryCellOnce) {
  const LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  const auto cells = traverse(grid, {0.025, 0.025}, {0.525, 0.025});
  ASSERT_EQ(cells.size(), 11u);
  for (int i = 0; i <= 10; ++i) EXPECT_EQ(cells[i], (CellIndex{i, 0}));
  const auto back = traverse(grid, {0.525, -0.01}, {0.025, -0.01});
  ASSERT_EQ(back.size(), 11u);
  EXPECT_EQ(back.front(), (CellIndex{10, -1}));
  EXPECT_EQ(back.back(), (CellIndex{0, -1}));
  EXPECT_EQ(traverse(grid, {0.01, 0.01}, {0.02, 0.03}).size(), 1u);
}

TEST(TraverseRay, ExactTraversalMatchesDenseSampling) {
  // Amanatides-Woo visits exactly the cells the segment touches: compare with a dense sampling
  // of the segment (which can only miss cells, never invent them) in many directions.
  const LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  for (int k = 0; k < 72; ++k) {
    const double angle = k * M_PI / 36 + 0.013;
    const Eigen::Vector2d a(0.0123, -0.0311);
    const Eigen::Vector2d b = a + 2.37 * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    const auto cells = traverse(grid, a, b);
    std::set<std::pair<int, int>> visited;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      visited.insert({cells[i].x, cells[i].y});
      if (i > 0) {  // 4-connected: one step along x or y
        EXPECT_EQ(std::abs(cells[i].x - cells[i - 1].x) + std::abs(cells[i].y - cells[i - 1].y), 1);
      }
    }
    EXPECT_EQ(visited.size(), cells.size()) << "a cell visited twice";
    EXPECT_EQ(cells.front(), grid.cellAt(a.x(), a.y()));
    EXPECT_EQ(cells.back(), grid.cellAt(b.x(), b.y()));
    std::set<std::pair<int, int>> sampled;
    for (int s = 0; s <= 100000; ++s) {
      const Eigen::Vector2d p = a + (b - a) * (s / 100000.0);
      const CellIndex c = grid.cellAt(p.x(), p.y());
      sampled.insert({c.x, c.y});
    }
    for (const auto& c : sampled) EXPECT_TRUE(visited.count(c)) << k;
    // Each visited cell lies within a cell diagonal of the segment's sampled cells.
    EXPECT_LE(visited.size(), sampled.size() + 2) << k;
  }
}

TEST(InsertScan, SingleBeamMarksFreeCellsAndAnOccupiedEnd) {
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  // Laser at the centre of cell (0, 0), beam along +x, 1.0 m: ends in cell (20, 0).
  const ScanInsertStats st = insertScan(makeScan({1.0f}), {0.025, 0.025, 0.0}, 30.0, &grid);
  EXPECT_EQ(st.hits, 1u);
  EXPECT_EQ(st.invalid, 0u);
  for (int x = 0; x < 20; ++x) {
    EXPECT_NEAR(grid.logOdds({x, 0}), -0.4, 1e-6) << x;
    EXPECT_FALSE(grid.obstacle({x, 0}));
  }
  EXPECT_NEAR(grid.logOdds({20, 0}), 0.85, 1e-6);
  EXPECT_TRUE(grid.obstacle({20, 0}));
  EXPECT_FALSE(grid.known({21, 0}));
  EXPECT_FALSE(grid.known({10, 1}));
  EXPECT_EQ(knownCells(grid), 21u);
}

TEST(InsertScan, RepeatedScansFollowEquationTwo) {
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  for (int k = 1; k <= 3; ++k) {
    insertScan(makeScan({1.0f}), {0.025, 0.025, 0.0}, 30.0, &grid);
    EXPECT_NEAR(grid.logOdds({20, 0}), 0.85 * k, 1e-5);
    EXPECT_NEAR(grid.probability({20, 0}), std::exp(0.85 * k) / (1 + std::exp(0.85 * k)), 1e-6);
    EXPECT_NEAR(grid.logOdds({7, 0}), std::max(-0.4 * k, -2.0), 1e-5);
  }
}

TEST(InsertScan, LaserPoseRotatesAndTranslatesBeams) {
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  // Laser at (1.025, 1.025) facing +y; beam at -90 deg in the laser frame points along +x.
  insertScan(makeScan({0.5f}, -M_PI / 2), {1.025, 1.025, M_PI / 2}, 30.0, &grid);
  EXPECT_TRUE(grid.obstacle(grid.cellAt(1.525, 1.025)));
  EXPECT_FALSE(grid.obstacle(grid.cellAt(1.275, 1.025)));
  EXPECT_TRUE(grid.known(grid.cellAt(1.275, 1.025)));
}

TEST(InsertScan, HitsWinOverMissesWithinOneScan) {
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  // Two beams along the same line: the 2 m beam passes through the 1 m beam's end cell.
  insertScan(makeScan({2.0f, 1.0f}), {0.025, 0.025, 0.0}, 30.0, &grid);
  EXPECT_NEAR(grid.logOdds({20, 0}), 0.85, 1e-6);  // hit only, not 0.85 - 0.4
  EXPECT_NEAR(grid.logOdds({40, 0}), 0.85, 1e-6);
  EXPECT_NEAR(grid.logOdds({10, 0}), -0.4, 1e-6);  // crossed by both beams, updated once
  EXPECT_NEAR(grid.logOdds({30, 0}), -0.4, 1e-6);
}

TEST(InsertScan, InvalidBeamsChangeNothing) {
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  const ScanInsertStats st = insertScan(makeScan({kNaN, 0.f, 0.05f, -1.f, -kInf}, 0.f, 0.3f),
                                        {0.025, 0.025, 0.0}, 30.0, &grid);
  EXPECT_EQ(st.invalid, 5u);
  EXPECT_EQ(st.hits, 0u);
  EXPECT_TRUE(grid.empty());
  EXPECT_EQ(knownCells(grid), 0u);
}

TEST(InsertScan, MaxRangeBeamsClearButMarkNothing) {
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  // range_max 4: readings 4.0, 81.9 and +inf are misses; they clear 2 m (max_free_range).
  const ScanInsertStats st =
      insertScan(makeScan({4.0f, 81.9f, kInf}, 0.f, 0.f, 4.f), {0.025, 0.025, 0.0}, 2.0, &grid);
  EXPECT_EQ(st.max_range, 3u);
  EXPECT_EQ(st.hits, 0u);
  for (int x = 0; x <= 40; ++x) {
    EXPECT_NEAR(grid.logOdds({x, 0}), -0.4, 1e-6) << x;  // 2.025 m ends in cell 40
  }
  EXPECT_FALSE(grid.known({41, 0}));
  EXPECT_FALSE(grid.known({80, 0}));
  EXPECT_EQ(knownCells(grid), 41u);

  // max_free_range is capped by the scan's range_max.
  LogOddsGrid2D capped(LogOddsGrid2D::Options{});
  insertScan(makeScan({5.0f}, 0.f, 0.f, 1.f), {0.025, 0.025, 0.0}, 30.0, &capped);
  EXPECT_EQ(knownCells(capped), 21u);

  // 0 ignores them.
  LogOddsGrid2D off(LogOddsGrid2D::Options{});
  const ScanInsertStats st_off =
      insertScan(makeScan({4.0f}, 0.f, 0.f, 4.f), {0.025, 0.025, 0.0}, 0.0, &off);
  EXPECT_TRUE(off.empty());
  EXPECT_EQ(st_off.invalid, 1u);
}

TEST(InsertScan, HitsNeverTurnedFreeByMaxRangeRaysOfTheSameScan) {
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  insertScan(makeScan({9.0f, 1.0f}, 0.f, 0.f, 9.f), {0.025, 0.025, 0.0}, 5.0, &grid);
  EXPECT_NEAR(grid.logOdds({20, 0}), 0.85, 1e-6);
  EXPECT_NEAR(grid.logOdds({60, 0}), -0.4, 1e-6);
}

}  // namespace
}  // namespace strata::mapping
