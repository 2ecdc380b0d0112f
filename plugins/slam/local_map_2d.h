// LocalMap2D: the map a scan is matched against, a sliding window of recent matched scans.
//
// Matching each scan against the previous one alone lets every small error accumulate, scan
// after scan. Matching against several recent scans placed at their estimated poses averages
// those errors and lets a scan that sees little (a corridor, a door) lean on what its
// predecessors saw; keeping only a window bounds both the cost and the damage of the drift
// that remains (this is the "local map" of the real-time correlative matcher's use in
// Cartographer, Hess et al., ICRA 2016, without the submap bookkeeping).
//
// Contract
// - insert(pose, points, normals): offers a matched scan (points and unit normals in the base
//   frame; a zero normal means none). It becomes a keyframe if the map is empty, or the pose is
//   farther than keyframe_distance or keyframe_angle from the newest keyframe; otherwise it is
//   dropped (a standing robot adds nothing, and so cannot drift). At most max_keyframes are
//   kept: the oldest leaves first. Returns whether it was kept.
// - field(): the likelihood field of every keyframe point in the map frame, with the segment
//   between two consecutive points of a scan filled in where they are closer than
//   join_distance (the same surface: a wall must be a ridge, not a row of bumps); pointGrid():
//   the keyframe points that have a normal, with those normals (mapNormals(), same order).
//   Both are rebuilt lazily, on the first request after a keyframe changed.
#pragma once

#include <cstddef>
#include <deque>
#include <vector>

#include "likelihood_field_2d.h"
#include "point_grid_2d.h"
#include "scan_points.h"
#include "strata/geometry.h"

namespace strata::slam {

struct LocalMapOptions {
  int max_keyframes = 30;
  double keyframe_distance = 0.2;  // metres
  double keyframe_angle = 0.15;    // radians
  // Likelihood field (correlative matcher).
  double resolution = 0.05;
  double sigma = 0.05;
  int coarse_factor = 4;
  double margin = 1.0;         // metres around the points, at least the search window
  double join_distance = 0.4;  // metres: neighbouring beams closer than this form a surface
  // Neighbour grid (ICP): bucket side, at least the largest correspondence distance.
  double neighbor_cell = 0.5;
};

class LocalMap2D {
 public:
  explicit LocalMap2D(LocalMapOptions options = {}) : options_(options) {}

  bool insert(const Pose2d& pose, const Points2d& points, const Points2d& normals);
  bool empty() const { return keyframes_.empty(); }
  std::size_t keyframes() const { return keyframes_.size(); }
  const LocalMapOptions& options() const { return options_; }

  const LikelihoodField2D& field();
  const PointGrid2D& pointGrid();
  const Points2d& mapNormals();

 private:
  struct Keyframe {
    Pose2d pose;
    Points2d points;
    Points2d normals;
  };

  LocalMapOptions options_;
  std::deque<Keyframe> keyframes_;
  bool field_dirty_ = true, grid_dirty_ = true;
  LikelihoodField2D field_;
  PointGrid2D grid_;
  Points2d map_normals_;
};

}  // namespace strata::slam
