#include "laser_scan_inserter_2d.h"

#include <algorithm>
#include <vector>

namespace strata::mapping {

ScanInsertStats insertScan(const msg::LaserScan& scan, const Pose2d& laser_in_map,
                           double max_free_range, LogOddsGrid2D* grid) {
  ScanInsertStats stats;
  grid->beginRound();
  const Eigen::Vector2d origin(laser_in_map.x, laser_in_map.y);
  const double free_length = std::min<double>(max_free_range, scan.range_max);

  // Ray ends in the map frame: hits first, then max-range misses.
  std::vector<Eigen::Vector2d> hits, misses;
  hits.reserve(scan.ranges.size());
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    const double angle = scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
    if (scan.valid(i)) {
      hits.push_back(laser_in_map * (static_cast<double>(scan.ranges[i]) * dir));
      continue;
    }
    const float r = scan.ranges[i];
    // valid() failed: a NaN, zero or short reading says nothing; r >= range_max is a miss.
    const bool max_range = std::isfinite(r) ? r >= scan.range_max : r > 0.f;
    if (max_range && free_length > 0.0) {
      misses.push_back(laser_in_map * (free_length * dir));
      ++stats.max_range;
    } else {
      ++stats.invalid;
    }
  }
  stats.hits = hits.size();
  if (hits.empty() && misses.empty()) return stats;

  // One growth for the whole scan rather than one per cell that falls outside.
  CellIndex lo = grid->cellAt(origin.x(), origin.y()), hi = lo;
  for (const auto* ends : {&hits, &misses}) {
    for (const Eigen::Vector2d& e : *ends) {
      const CellIndex c = grid->cellAt(e.x(), e.y());
      lo = {std::min(lo.x, c.x), std::min(lo.y, c.y)};
      hi = {std::max(hi.x, c.x), std::max(hi.y, c.y)};
    }
  }
  grid->growToContain(lo, hi);
  // Every cell of [lo, hi] at its extremes is a ray's end or the origin, each updated below.
  grid->markObserved(lo, hi);

  for (const Eigen::Vector2d& e : hits) grid->updateHitInside(grid->cellAt(e.x(), e.y()));
  for (const Eigen::Vector2d& e : hits) {
    const CellIndex end = grid->cellAt(e.x(), e.y());
    traverseRay(*grid, origin, e, [&](CellIndex c) {
      if (!(c == end)) grid->updateMissInside(c);
    });
  }
  for (const Eigen::Vector2d& e : misses) {
    traverseRay(*grid, origin, e, [&](CellIndex c) { grid->updateMissInside(c); });
  }
  return stats;
}

}  // namespace strata::mapping
