// Laser scans as 2D point sets: the input every scan matcher of this plugin works on.
//
// Contract
// - scanToPoints() turns each valid beam (LaserScan::valid(): finite, inside [range_min,
//   range_max)) whose range is also inside [options.min_range, options.max_range] into a point
//   in the robot's base frame: laser_pose * (r cos a, r sin a). Max-range misses and invalid
//   readings give no point. Points keep beam order, which estimateNormals() relies on.
// - estimateNormals() fits a line to each point and its beam-order neighbours (up to
//   `half_window` on each side, only those closer than `max_neighbor_distance` to it, or than
//   neighborGate() allows for a laser with few beams, so a depth jump between two objects
//   never joins them) and returns its unit normal, or a zero
//   vector where fewer than 3 points are close or the neighbourhood is not line-like (the
//   smaller PCA eigenvalue above 1/10 of the larger one: a corner, clutter).
// - voxelFilter() keeps one point per square cell of side `cell` (the centroid of the points
//   falling into it), so dense near-range returns do not outweigh sparse far ones and the
//   matchers' cost stays bounded. Output order is by cell, not by beam.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "strata/geometry.h"
#include "strata/messages.h"
#include "strata/params.h"

namespace strata::slam {

using Points2d = std::vector<Eigen::Vector2d>;

struct ScanPointsOptions {
  double min_range = 0.0;   // metres; beams nearer than this are dropped (robot parts)
  double max_range = 30.0;  // metres; beams farther are dropped (sparse, angle-sensitive)
  Pose2d laser_pose;        // the laser in the base frame
};

Points2d scanToPoints(const msg::LaserScan& scan, const ScanPointsOptions& options);

// The params every slam stage reads the same way, from schema-validated, default-filled params:
// laser_pose [x, y, theta], min_range < max_range (scanPointsOptions), and a [base, per unit]
// pair (readPair). A violation is an InputError naming the param.
ScanPointsOptions scanPointsOptions(const Params& params);
void readPair(const Params& params, const std::string& key, double out[2]);

// The angular spacing of a scan's beams, read off its points in beam order (the smallest angle,
// seen from the base frame's origin, between consecutive points; 0 for fewer than 2): what a
// neighbour gate must allow for a laser with few beams.
double beamSpacing(const Points2d& points);

// The gate for two points `beams` beams apart at range `range`: the larger of `base` and 2.5
// times the spacing a surface at up to 66 degrees of incidence has there (range * spacing *
// beams / cos 66deg is 2.5 times range * spacing * beams). So a 45-beam scan (a 180-beam laser
// decimated by 4) still joins a wall's points, while a 361-beam one keeps today's gate.
inline double neighborGate(double base, double range, double spacing, int beams) {
  return std::max(base, 2.5 * range * spacing * beams);
}

// max_neighbor_distance is widened by neighborGate() from the points' own beamSpacing().
Points2d estimateNormals(const Points2d& points, double max_neighbor_distance, int half_window);
// The unit normal of the line through `count` points given their sum and the sum of their outer
// products, or zero where they are fewer than 3 or not on a line (the smaller spread above a
// tenth of the larger).
Eigen::Vector2d lineNormal(const Eigen::Vector2d& sum, const Eigen::Matrix2d& outer, int count);

Points2d voxelFilter(const Points2d& points, double cell);

// Cartographer's adaptive voxel filter (Hess et al. 2016; its AdaptiveVoxelFilter): the voxel
// filter of side `cell`; if that keeps more than `min_points`, one of those points per square of
// the largest side up to `max_cell` that still keeps at least `min_points` (bisection, 6 steps;
// a kept point, not a centroid, so that it stays on its surface), so that a dense scan (a
// 1081-beam UTM-30LX at close range) costs the matcher what a sparse one does, while a sparse
// scan keeps every point it has. min_points 0: the plain filter.
Points2d adaptiveVoxelFilter(const Points2d& points, double cell, double max_cell,
                             std::size_t min_points);

// The same choice of side for a keyframe that must keep its beam order and normals: thins
// `points` and `normals` (same size) in place to the first point of each square cell, in beam
// order, with the largest side up to `max_cell` that keeps at least `min_points`; nothing
// happens to a scan of at most min_points points (or min_points 0).
void adaptiveThin(Points2d& points, Points2d& normals, double max_cell, std::size_t min_points);

}  // namespace strata::slam
