#include "point_grid_2d.h"

#include <algorithm>
#include <limits>

namespace strata::slam {

void PointGrid2D::build(const std::vector<Eigen::Vector2d>& points, double cell) {
  points_ = points;
  cell_ = cell;
  inv_cell_ = 1.0 / cell;
  start_.clear();
  order_.clear();
  if (points.empty()) {
    width_ = height_ = 0;
    return;
  }
  Eigen::Vector2d lo = points.front(), hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  origin_ = lo;
  width_ = static_cast<int>((hi.x() - lo.x()) * inv_cell_) + 1;
  height_ = static_cast<int>((hi.y() - lo.y()) * inv_cell_) + 1;
  const std::size_t buckets = static_cast<std::size_t>(width_) * height_;
  start_.assign(buckets + 1, 0);
  std::vector<int> bucket_of(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int bx = std::min(width_ - 1, static_cast<int>((points[i].x() - lo.x()) * inv_cell_));
    const int by = std::min(height_ - 1, static_cast<int>((points[i].y() - lo.y()) * inv_cell_));
    bucket_of[i] = by * width_ + bx;
    ++start_[bucket_of[i] + 1];
  }
  for (std::size_t b = 0; b < buckets; ++b) start_[b + 1] += start_[b];
  order_.resize(points.size());
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i)
    order_[fill[bucket_of[i]]++] = static_cast<int>(i);
}

int PointGrid2D::nearest(const Eigen::Vector2d& q, double max_distance) const {
  if (points_.empty() || max_distance <= 0.0) return -1;
  double best = max_distance * max_distance;
  int best_index = -1;
  const int cx = static_cast<int>(std::floor((q.x() - origin_.x()) * inv_cell_));
  const int cy = static_cast<int>(std::floor((q.y() - origin_.y()) * inv_cell_));
  const int rings = static_cast<int>(std::ceil(max_distance * inv_cell_));
  auto scan = [&](int bx, int by) {
    if (bx < 0 || by < 0 || bx >= width_ || by >= height_) return;
    const int b = by * width_ + bx;
    for (int k = start_[b]; k < start_[b + 1]; ++k) {
      const double d2 = (points_[order_[k]] - q).squaredNorm();
      if (d2 < best) {
        best = d2;
        best_index = order_[k];
      }
    }
  };
  for (int ring = 0; ring <= rings; ++ring) {
    // Every point outside rings 0..ring-1 is at least (ring - 1) cells away from q.
    if (ring > 0 && best <= (ring - 1) * cell_ * (ring - 1) * cell_) break;
    if (ring > 0 && (cy - ring >= height_ || cy + ring < 0 || cx - ring >= width_ || cx + ring < 0)) {
      continue;  // the whole ring lies outside the grid
    }
    if (ring == 0) {
      scan(cx, cy);
      continue;
    }
    for (int bx = cx - ring; bx <= cx + ring; ++bx) {
      scan(bx, cy - ring);
      scan(bx, cy + ring);
    }
    for (int by = cy - ring + 1; by <= cy + ring - 1; ++by) {
      scan(cx - ring, by);
      scan(cx + ring, by);
    }
  }
  return best_index;
}

}  // namespace strata::slam
