#include "local_map_2d.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

#include "scan_points.h"

namespace strata::slam {
namespace {
// The radius within which a map point without a normal of its own looks for the line it lies
// on (metres): a 45-beam scan's points are 0.35 m apart at 5 m.
constexpr double kFillRadius = 0.5;
}  // namespace

bool LocalMap2D::accepts(const Pose2d& pose) const {
  if (keyframes_.empty()) return true;
  const Pose2d delta = keyframes_.back().pose.inverse() * pose;
  return std::hypot(delta.x, delta.y) >= options_.keyframe_distance ||
         std::abs(delta.theta) >= options_.keyframe_angle;
}

bool LocalMap2D::insert(const Pose2d& pose, const Points2d& points, const Points2d& normals) {
  if (!accepts(pose)) return false;
  keyframes_.push_back({pose, points, normals});
  while (static_cast<int>(keyframes_.size()) > options_.max_keyframes) keyframes_.pop_front();
  grid_dirty_ = true;
  if (options_.field) insertIntoSubmaps(keyframes_.back());
  return true;
}

void LocalMap2D::clear() {
  keyframes_.clear();
  submaps_.clear();
  grid_dirty_ = true;
}

Points2d LocalMap2D::pointsNear(const Eigen::Vector2d& center, double radius) const {
  Points2d out;
  const double r2 = radius * radius;
  for (const Keyframe& k : keyframes_) {
    for (const auto& q : k.points) {
      const Eigen::Vector2d p = k.pose * q;
      if ((p - center).squaredNorm() <= r2) out.push_back(p);
    }
  }
  return out;
}

const LikelihoodField2D& LocalMap2D::field() {
  return submaps_.empty() ? empty_field_ : submaps_.front().field;
}

void LocalMap2D::insertIntoSubmaps(const Keyframe& k) {
  Points2d all;
  const double beams = beamSpacing(k.points);
  const double spacing = 0.5 * options_.resolution;
  for (std::size_t i = 0; i < k.points.size(); ++i) {
    const Eigen::Vector2d p = k.pose * k.points[i];
    if (i > 0) {
      const Eigen::Vector2d q = all.back();
      const double d2 = (p - q).squaredNorm();
      const double join = neighborGate(
          options_.join_distance, std::min(k.points[i].norm(), k.points[i - 1].norm()), beams, 1);
      if (d2 < join * join && d2 > spacing * spacing) {
        const int steps = static_cast<int>(std::sqrt(d2) / spacing);
        for (int s = 1; s < steps; ++s) all.push_back(q + (p - q) * (double(s) / steps));
      }
    }
    all.push_back(p);
  }
  const int half = std::max(1, options_.max_keyframes / 2);
  if (submaps_.empty() || submaps_.back().keyframes >= half) {
    submaps_.emplace_back();
    submaps_.back().field.reset(options_.resolution, options_.sigma, options_.coarse_factor,
                                options_.margin);
  }
  for (auto& s : submaps_) {
    s.field.insert(all);
    ++s.keyframes;
  }
  while (submaps_.size() > 1 && submaps_.front().keyframes >= options_.max_keyframes) {
    submaps_.pop_front();
  }
}

const PointGrid2D& LocalMap2D::pointGrid() {
  if (grid_dirty_) {
    Points2d all;
    map_normals_.clear();
    // Newest first, one point per thin_cell: a wall seen from 200 keyframes is one layer of
    // points, not 200, and the nearest-neighbour search stays cheap.
    std::unordered_set<std::uint64_t> taken;
    const double inv_cell = options_.thin_cell > 0.0 ? 1.0 / options_.thin_cell : 0.0;
    // Whether p's thin_cell is still free (and now taken); always with no thinning.
    const auto take = [&](const Eigen::Vector2d& p) {
      if (inv_cell <= 0.0) return true;
      const auto ix =
          static_cast<std::uint32_t>(static_cast<std::int64_t>(std::floor(p.x() * inv_cell)));
      const auto iy =
          static_cast<std::uint32_t>(static_cast<std::int64_t>(std::floor(p.y() * inv_cell)));
      return taken.insert((static_cast<std::uint64_t>(ix) << 32) | iy).second;
    };
    for (auto k = keyframes_.rbegin(); k != keyframes_.rend(); ++k) {
      const double c = std::cos(k->pose.theta), s = std::sin(k->pose.theta);
      for (std::size_t i = 0; i < k->points.size(); ++i) {
        const Eigen::Vector2d& n = k->normals[i];
        if (n.isZero()) continue;
        const Eigen::Vector2d p = k->pose * k->points[i];
        if (!take(p)) continue;
        all.push_back(p);
        map_normals_.emplace_back(c * n.x() - s * n.y(), s * n.x() + c * n.y());
      }
    }
    // Points whose own scan gave them no normal (too few neighbours among its beams: a sparse
    // scan, a wall at a grazing angle) take one from the map's points around them, where other
    // keyframes' points fill in between the beams; a point that is not on a line there either
    // stays out.
    {
      std::vector<Eigen::Vector2d> bare;
      for (auto k = keyframes_.rbegin(); k != keyframes_.rend(); ++k) {
        for (std::size_t i = 0; i < k->points.size(); ++i) {
          if (!k->normals[i].isZero()) continue;
          const Eigen::Vector2d p = k->pose * k->points[i];
          if (take(p)) bare.push_back(p);
        }
      }
      if (!bare.empty()) {
        std::vector<Eigen::Vector2d> every = all;
        every.insert(every.end(), bare.begin(), bare.end());
        PointGrid2D around;
        around.build(every, kFillRadius);
        for (const Eigen::Vector2d& p : bare) {
          Eigen::Vector2d sum = Eigen::Vector2d::Zero();
          Eigen::Matrix2d outer = Eigen::Matrix2d::Zero();
          int count = 0;
          around.forEachWithin(p, kFillRadius, [&](int j) {
            sum += every[static_cast<std::size_t>(j)];
            outer +=
                every[static_cast<std::size_t>(j)] * every[static_cast<std::size_t>(j)].transpose();
            ++count;
          });
          const Eigen::Vector2d n = lineNormal(sum, outer, count);
          if (n.isZero()) continue;
          all.push_back(p);
          map_normals_.push_back(n);
        }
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
