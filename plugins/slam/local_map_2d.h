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
// - field() (only with options.field): the likelihood field of a submap. Keyframes go into
//   overlapping submaps, as in Cartographer: a new submap starts every max_keyframes / 2
//   keyframes, each keyframe is inserted (incrementally) into every active submap, and a
//   submap retires once it holds max_keyframes. field() is the oldest active one, which holds
//   between max_keyframes / 2 and max_keyframes of the latest keyframes: rebuilding nothing,
//   the cost per keyframe is that of its own points. Between two consecutive points of a scan
//   closer than join_distance, or than neighborGate() allows for a laser with few beams
//   (scan_points.h), (the same surface) the segment is filled in: a wall must be a
//   ridge of the likelihood, not a row of bumps at the beams' hits.
// - pointGrid(): the points of the latest max_keyframes keyframes that have a normal, with
//   those normals (mapNormals(), same order), at most one per thin_cell square (the newest
//   keyframe's); rebuilt lazily after a keyframe was added.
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
  int max_keyframes = 200;
  double keyframe_distance = 0.5;  // metres
  double keyframe_angle = 0.3;     // radians
  // Likelihood field (correlative matcher).
  double resolution = 0.05;
  double sigma = 0.05;
  int coarse_factor = 4;
  double margin = 1.0;         // metres around the points, at least the search window
  double join_distance = 0.4;  // metres: neighbouring beams closer than this form a surface
  bool field = true;           // maintain the submaps' likelihood fields
  // Neighbour grid (ICP): bucket side; the search reads the buckets around a query ring by ring,
  // so small buckets read few points near a wall (200 keyframes put many on each).
  double neighbor_cell = 0.1;
  double thin_cell = 0.0;  // metres: at most one map point per cell, the newest keyframe's; 0: all
};

class LocalMap2D {
 public:
  explicit LocalMap2D(LocalMapOptions options = {}) : options_(options) {}

  bool insert(const Pose2d& pose, const Points2d& points, const Points2d& normals);
  // Whether insert() at this pose would keep a keyframe (so that a caller prepares one only then).
  bool accepts(const Pose2d& pose) const;
  bool empty() const { return keyframes_.empty(); }
  // Forgets every keyframe and submap (the next insert starts a new map).
  void clear();
  // The keyframes' points in the map frame that lie within `radius` of `center` (for a
  // relocalisation over a wider window than the matchers search).
  Points2d pointsNear(const Eigen::Vector2d& center, double radius) const;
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
  struct Submap {
    LikelihoodField2D field;
    int keyframes = 0;
  };
  void insertIntoSubmaps(const Keyframe& keyframe);

  std::deque<Keyframe> keyframes_;
  std::deque<Submap> submaps_;
  bool grid_dirty_ = true;
  LikelihoodField2D empty_field_;
  PointGrid2D grid_;
  Points2d map_normals_;
};

}  // namespace strata::slam
