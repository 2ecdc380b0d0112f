// PointGrid2D: nearest-neighbour lookup in a 2D point map through a uniform grid of buckets.
//
// Scan matching asks for the nearest map point within a small radius (the ICP correspondence
// gate), so a grid whose cell side equals that radius answers each query from the 3 x 3 cells
// around the query: no tree, no allocation per query, and building it is one counting sort.
//
// Contract
// - build(points, cell): buckets every point; the grid spans the points' bounding box.
// - nearest(q, max_distance): the index of the map point nearest to q among those within
//   max_distance, or -1. Exact as long as max_distance <= cell (the 3 x 3 cells hold every
//   point within one cell side); larger radii are clamped to the cell side.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace strata::slam {

class PointGrid2D {
 public:
  void build(const std::vector<Eigen::Vector2d>& points, double cell);
  int nearest(const Eigen::Vector2d& q, double max_distance) const;
  bool empty() const { return points_.empty(); }
  double cell() const { return cell_; }
  const std::vector<Eigen::Vector2d>& points() const { return points_; }

 private:
  double cell_ = 0.5, inv_cell_ = 2.0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  int width_ = 0, height_ = 0;
  std::vector<Eigen::Vector2d> points_;
  std::vector<int> start_;  // bucket b holds order_[start_[b] .. start_[b + 1])
  std::vector<int> order_;
};

}  // namespace strata::slam
