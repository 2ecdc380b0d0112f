// Inserting a laser scan into a LogOddsGrid2D: the measurement update of eq. (2) for every beam.
//
// Steps, per scan:
//   1. Open an update round on the grid (each cell takes at most one update per scan).
//   2. Place every beam: its end point is laser_in_map * (r cos a, r sin a), a = angle_min +
//      i * angle_increment. Invalid beams (NaN, inf, 0, below range_min; see LaserScan::valid())
//      are skipped. A max-range miss (r >= range_max, or +inf as REP 117 writes "no return")
//      becomes a free ray of length min(max_free_range, range_max) with no end point;
//      max_free_range = 0 drops such beams.
//   3. Grow the grid once to the bounding box of the sensor origin and every ray end.
//   4. Hits: the cell of each valid beam's end point takes l_occ.
//   5. Misses: every cell a ray crosses from the sensor origin, except the end point's cell for a
//      hit, takes l_free; the cells of a max-range ray all take l_free, its last one included.
//      Because hits went first and a cell takes one update per round, a cell that holds an end
//      point stays a hit even when another beam of the same scan passes through it.
//
// Rays are traversed with the exact grid traversal of Amanatides and Woo, "A Fast Voxel
// Traversal Algorithm for Ray Tracing", Eurographics 1987: every cell the segment touches, in
// order, stepping across whichever cell border (x or y) the segment meets first. Unlike
// Bresenham's line through cell centres, no cell the beam really crossed is skipped, and the
// sensor origin need not sit at a cell centre.
//
// The scan is taken as instantaneous at its stamp (the motion during one sweep is ignored).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <limits>

#include "log_odds_grid_2d.h"
#include "strata/geometry.h"
#include "strata/messages.h"

namespace strata::mapping {

struct ScanInsertStats {
  std::size_t hits = 0;       // valid beams, end point marked
  std::size_t max_range = 0;  // max-range misses that cleared free space
  std::size_t invalid = 0;    // skipped beams (and max-range misses when max_free_range = 0)
};

// Calls visit(cell) for every cell the segment from `from` to `to` (map frame, metres) crosses,
// in order from the cell of `from` to the cell of `to`, both included (Amanatides-Woo). A
// template, so the per-cell call inlines in the hot loop.
template <class Visit>
void traverseRay(const LogOddsGrid2D& grid, const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                 Visit&& visit) {
  const double inv_res = 1.0 / grid.resolution();
  const Eigen::Vector2d a = from * inv_res, b = to * inv_res;  // in cells
  CellIndex c = grid.cellAt(from.x(), from.y());
  const CellIndex end = grid.cellAt(to.x(), to.y());
  const Eigen::Vector2d d = b - a;
  // From the end cell, not the sign of d, so that a rounding at a border can never step away.
  const int step_x = end.x >= c.x ? 1 : -1, step_y = end.y >= c.y ? 1 : -1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // t (0 at `from`, 1 at `to`) at which the segment meets the next vertical / horizontal border,
  // and the t it takes to cross one whole cell.
  const double delta_x = d.x() != 0 ? 1.0 / std::abs(d.x()) : kInf;
  const double delta_y = d.y() != 0 ? 1.0 / std::abs(d.y()) : kInf;
  double t_x = d.x() != 0 ? (step_x > 0 ? c.x + 1 - a.x() : a.x() - c.x) * delta_x : kInf;
  double t_y = d.y() != 0 ? (step_y > 0 ? c.y + 1 - a.y() : a.y() - c.y) * delta_y : kInf;
  // The cell count is fixed by the end cell, so rounding in t can reorder two near-simultaneous
  // steps but never lose or add one: an axis already at its end column/row never steps again.
  const int steps = std::abs(end.x - c.x) + std::abs(end.y - c.y);
  visit(c);
  for (int i = 0; i < steps; ++i) {
    const bool x_done = c.x == end.x, y_done = c.y == end.y;
    if (y_done || (!x_done && t_x < t_y)) {
      c.x += step_x;
      t_x += delta_x;
    } else {
      c.y += step_y;
      t_y += delta_y;
    }
    visit(c);
  }
}

// Inserts one scan taken with the laser at `laser_in_map` (the pose of the scan's frame in the
// map frame). max_free_range is in metres (>= 0).
ScanInsertStats insertScan(const msg::LaserScan& scan, const Pose2d& laser_in_map,
                           double max_free_range, LogOddsGrid2D* grid);

}  // namespace strata::mapping
