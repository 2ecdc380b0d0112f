#include "local_map_2d.h"

#include <cmath>

namespace strata::slam {

bool LocalMap2D::insert(const Pose2d& pose, const Points2d& points, const Points2d& normals) {
  if (!keyframes_.empty()) {
    const Pose2d delta = keyframes_.back().pose.inverse() * pose;
    if (std::hypot(delta.x, delta.y) < options_.keyframe_distance &&
        std::abs(delta.theta) < options_.keyframe_angle) {
      return false;
    }
  }
  keyframes_.push_back({pose, points, normals});
  while (static_cast<int>(keyframes_.size()) > options_.max_keyframes) keyframes_.pop_front();
  field_dirty_ = grid_dirty_ = true;
  return true;
}

const LikelihoodField2D& LocalMap2D::field() {
  if (field_dirty_) {
    Points2d all;
    const double join2 = options_.join_distance * options_.join_distance;
    const double spacing = 0.5 * options_.resolution;
    for (const auto& k : keyframes_) {
      for (std::size_t i = 0; i < k.points.size(); ++i) {
        const Eigen::Vector2d p = k.pose * k.points[i];
        if (i > 0) {
          // Neighbouring beams that hit the same surface: fill the gap between them, so that
          // a wall is a ridge of the likelihood, not a row of bumps at the beams' hits that
          // would pull the next scan's points towards them.
          const Eigen::Vector2d q = all.back();
          const double d2 = (p - q).squaredNorm();
          if (d2 < join2 && d2 > spacing * spacing) {
            const int steps = static_cast<int>(std::sqrt(d2) / spacing);
            for (int s = 1; s < steps; ++s) all.push_back(q + (p - q) * (double(s) / steps));
          }
        }
        all.push_back(p);
      }
    }
    field_.build(all, options_.resolution, options_.sigma, options_.coarse_factor, options_.margin);
    field_dirty_ = false;
  }
  return field_;
}

const PointGrid2D& LocalMap2D::pointGrid() {
  if (grid_dirty_) {
    Points2d all;
    map_normals_.clear();
    for (const auto& k : keyframes_) {
      const double c = std::cos(k.pose.theta), s = std::sin(k.pose.theta);
      for (std::size_t i = 0; i < k.points.size(); ++i) {
        const Eigen::Vector2d& n = k.normals[i];
        if (n.isZero()) continue;
        all.push_back(k.pose * k.points[i]);
        map_normals_.emplace_back(c * n.x() - s * n.y(), s * n.x() + c * n.y());
      }
    }
    grid_.build(all, options_.neighbor_cell);
    grid_dirty_ = false;
  }
  return grid_;
}

const Points2d& LocalMap2D::mapNormals() {
  pointGrid();
  return map_normals_;
}

}  // namespace strata::slam
