#include "stereo_inserter_2d.h"

#include <algorithm>
#include <cmath>

#include "laser_scan_inserter_2d.h"

namespace strata::mapping {
namespace {

// Below this planar ray length (metres) a point sits straight under the camera: its ray has no
// direction in the plane to put a band on.
constexpr double kMinPlanarRay = 1e-6;

}  // namespace

StereoInsertStats insertStereoPoints(const std::vector<StereoPoint>& points,
                                     const Pose2d& laser_in_map, double bound_sigmas,
                                     bool clear_free, LogOddsGrid2D* grid, double free_min_range) {
  StereoInsertStats stats;
  grid->beginRound();
  struct Ray {
    Eigen::Vector2d free_start, free_end, band_start, band_end;
  };
  std::vector<Ray> rays;
  rays.reserve(points.size());
  for (const StereoPoint& p : points) {
    const Eigen::Vector2d d = p.xy - p.origin;
    const double r = d.norm();
    if (r < kMinPlanarRay) continue;
    const Eigen::Vector2d dir = d / r;
    const double half = bound_sigmas * p.sigma_plane;
    // band_floor is a planar range from the laser origin; along this ray (which starts at the
    // camera's projected origin) it lies r - |xy| further. free_until is a length along it.
    const double to_ray = r - p.xy.norm();
    // The band never reaches behind the camera, nor in front of the return that explains it.
    const double s_band = std::max({0.0, r - half, p.band_floor + to_ray});
    // ... nor behind the laser return that explains it (step 3 (b)).
    const double s_band_end = std::min(r + half, p.band_ceil + to_ray);
    if (s_band_end < s_band) continue;
    const double s_free = std::clamp(p.free_until, 0.0, s_band);
    const double s_free_start = std::min(std::max(free_min_range, 0.0), s_free);
    rays.push_back(
        {laser_in_map * (p.origin + s_free_start * dir), laser_in_map * (p.origin + s_free * dir),
         laser_in_map * (p.origin + s_band * dir), laser_in_map * (p.origin + s_band_end * dir)});
  }
  stats.points = rays.size();
  // Hits first: a cell in any point's band stays occupied for this frame even when another
  // point's free ray crosses it (one update per cell per round, first wins).
  for (const Ray& ray : rays) {
    traverseRay(*grid, ray.band_start, ray.band_end, [&](CellIndex c) {
      if (grid->updateHit(c)) ++stats.occupied_cells;
    });
  }
  if (clear_free) {
    for (const Ray& ray : rays) {
      if ((ray.free_end - ray.free_start).squaredNorm() == 0.0) continue;
      traverseRay(*grid, ray.free_start, ray.free_end, [&](CellIndex c) {
        if (grid->updateMiss(c)) ++stats.free_cells;
      });
    }
  }
  return stats;
}

}  // namespace strata::mapping
