// BranchAndBoundMatcher: exact correlative search of a scan over a wide window of a finished
// submap, for loop closure.
//
// Hess, Kohler, Rapp and Andor, "Real-Time Loop Closure in 2D LIDAR SLAM", ICRA 2016,
// section V-D and Algorithm 3. The score of a pose is the mean of the submap's likelihood
// (LikelihoodField2D, in [0, 1]) at the scan's points; the search finds the best pose on the
// grid of translations (one cell apart) and rotations (one step moves a point at the
// scan's 90th-percentile range by about a cell) over the whole window, exactly, without visiting
// most of it:
//   1. Precomputation (once per submap, PrecomputationStack): for each level h = 0..H, a grid
//      whose cell (x, y) holds the maximum of the fine likelihood over the 2^h x 2^h cells
//      [x, x + 2^h) x [y, y + 2^h). Stored as bytes (0..255), as Cartographer does, over the
//      bounding box of the cells above zero only, so that a submap's stack costs (H + 1) bytes
//      per cell it knows.
//   2. For each rotation of the window, the points are rotated once and discretised.
//   3. Depth-first branch and bound: a node (rotation, level h, offset (u, v)) covers the
//      2^h x 2^h translations [u, u + 2^h) x [v, v + 2^h); its bound, the mean of level h at
//      the points shifted by (u, v), is at least the score of every translation it covers.
//      Children are visited best bound first; a node whose bound is not above the best score
//      found (initially min_score) is cut with everything under it. A leaf (h = 0) is a scored
//      pose.
// Returns the best pose whose score exceeds min_score, or nothing. The window is centred on
// the initial pose; translations beyond linear_window are not candidates.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "likelihood_field_2d.h"
#include "scan_points.h"
#include "strata/geometry.h"

namespace strata::slam {

class PrecomputationStack {
 public:
  // levels: H + 1 (H = levels - 1 is the coarsest, 2^H cells wide).
  PrecomputationStack(const LikelihoodField2D& field, int levels);

  int levels() const { return static_cast<int>(grids_.size()); }
  double resolution() const { return resolution_; }
  const Eigen::Vector2d& origin() const { return origin_; }
  int cellX(double x) const { return static_cast<int>(std::floor((x - origin_.x()) / resolution_)); }
  int cellY(double y) const { return static_cast<int>(std::floor((y - origin_.y()) / resolution_)); }
  // Level h at fine cell (x, y): the maximum over [x, x + 2^h) x [y, y + 2^h); 0 off the grid.
  // The grid holds only the cells where the likelihood is above zero (no padding): a cell
  // before the first, whose span still reaches the grid, reads the first cell's value, the
  // maximum over a span that holds its own, so it is still an upper bound.
  std::uint8_t at(int h, int x, int y) const {
    if (static_cast<unsigned>(x) < static_cast<unsigned>(width_) &&
        static_cast<unsigned>(y) < static_cast<unsigned>(height_)) {
      return grids_[static_cast<std::size_t>(h)][static_cast<std::size_t>(y) * width_ + x];
    }
    return outside(h, x, y);
  }
  std::size_t bytes() const;

 private:
  double resolution_ = 0.05;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  int width_ = 0, height_ = 0;
  std::vector<std::vector<std::uint8_t>> grids_;

  // at() off the grid (the rare case: kept out of the hot path).
  std::uint8_t outside(int h, int x, int y) const {
    if (x < 0) {
      if (x <= -(1 << h)) return 0;
      x = 0;
    }
    if (y < 0) {
      if (y <= -(1 << h)) return 0;
      y = 0;
    }
    if (x >= width_ || y >= height_) return 0;
    return grids_[static_cast<std::size_t>(h)][static_cast<std::size_t>(y) * width_ + x];
  }
};

struct BranchAndBoundOptions {
  double linear_window = 4.0;   // metres, half-width in x and y
  double angular_window = 0.5;  // radians, half-width
  double min_score = 0.55;      // mean likelihood
};

struct BranchAndBoundResult {
  Pose2d pose;
  double score = 0.0;
  long nodes_visited = 0;  // bounds and scores evaluated (for benchmarks)
};

// The search's angular step for these points (base frame) at a grid resolution (metres).
double branchAndBoundAngularStep(const Points2d& points, double resolution);

// points: the scan in the base frame. initial: the pose guess in the submap's frame.
std::optional<BranchAndBoundResult> branchAndBoundMatch(const Points2d& points,
                                                        const Pose2d& initial,
                                                        const PrecomputationStack& stack,
                                                        const BranchAndBoundOptions& options);

}  // namespace strata::slam
