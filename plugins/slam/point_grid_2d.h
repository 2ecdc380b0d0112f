// PointGrid2D: nearest-neighbour lookup in a 2D point map through a uniform grid of buckets.
//
// Scan matching asks for the nearest map point within a radius (the ICP correspondence gate).
// The buckets are searched in square rings around the query's, nearest ring first, and the
// search stops once no farther ring can hold anything nearer than the best so far: with small
// buckets, a query near a wall reads a few buckets, not every point within the gate. No tree,
// no allocation per query, and building the grid is one counting sort.
//
// Contract
// - build(points, cell): buckets every point (bucket side `cell`); the grid spans the points'
//   bounding box.
// - nearest(q, max_distance): the index of the map point nearest to q among those closer than
//   max_distance (exact, any radius), or -1.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace strata::slam {

class PointGrid2D {
 public:
  void build(const std::vector<Eigen::Vector2d>& points, double cell);
  int nearest(const Eigen::Vector2d& q, double max_distance) const;
  // Calls visit(index) for every point closer to q than radius, in no particular order.
  template <class Visit>
  void forEachWithin(const Eigen::Vector2d& q, double radius, Visit&& visit) const {
    if (points_.empty()) return;
    const int x0 =
        std::max(0, static_cast<int>(std::floor((q.x() - radius - origin_.x()) * inv_cell_)));
    const int y0 =
        std::max(0, static_cast<int>(std::floor((q.y() - radius - origin_.y()) * inv_cell_)));
    const int x1 = std::min(
        width_ - 1, static_cast<int>(std::floor((q.x() + radius - origin_.x()) * inv_cell_)));
    const int y1 = std::min(
        height_ - 1, static_cast<int>(std::floor((q.y() + radius - origin_.y()) * inv_cell_)));
    for (int by = y0; by <= y1; ++by) {
      for (int bx = x0; bx <= x1; ++bx) {
        const int b = by * width_ + bx;
        for (int k = start_[b]; k < start_[b + 1]; ++k) {
          if ((points_[order_[k]] - q).squaredNorm() < radius * radius) visit(order_[k]);
        }
      }
    }
  }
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
