#include "correlative_matcher.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace strata::slam {

namespace {

struct Block {
  float bound;
  int angle;   // index into the angle list
  int u0, v0;  // first fine offset of the block, in cells
};

// Smallest |offset| over [lo, hi].
int nearestToZero(int lo, int hi) {
  if (lo <= 0 && hi >= 0) return 0;
  return lo > 0 ? lo : -hi;
}

// Gauss-Newton cost of a pose: squared distances to the map in units of the likelihood's sigma
// (capped at 3 sigma: points without a counterpart do not pull), plus the motion prior.
double refineCost(const Points2d& points, const Pose2d& pose, const MotionPrior& prior,
                  const LikelihoodField2D& field, double inv_s2) {
  double cost = 0.0;
  for (const auto& p : points) cost += field.squaredDistance(pose * p, nullptr) * inv_s2;
  const double dx = pose.x - prior.prediction.x, dy = pose.y - prior.prediction.y;
  const double dt = normalizeAngle(pose.theta - prior.prediction.theta);
  return cost + (dx * dx + dy * dy) / (prior.sigma_xy * prior.sigma_xy) +
         dt * dt / (prior.sigma_theta * prior.sigma_theta);
}

}  // namespace

MatchResult CorrelativeMatcher::match(const Points2d& points, const MotionPrior& prior,
                                      const LikelihoodField2D& field) const {
  MatchResult m =
      search(points, prior, field,
             std::min(options_.linear_window, options_.window_sigmas * prior.sigma_xy),
             std::min(options_.angular_window, options_.window_sigmas * prior.sigma_theta));
  if (m.ok || m.failure != "score below min_score") return m;
  // A broad rotation prior, not none: a corridor looks the same turned by pi, and without any
  // prior the recovery would flip the robot there.
  MotionPrior relaxed = prior;
  relaxed.sigma_theta = std::max(prior.sigma_theta, 1.0);
  MatchResult r = search(points, relaxed, field, options_.recovery_linear_window,
                         options_.recovery_angular_window);
  if (!r.ok) r.pose = prior.prediction;
  return r;
}

MatchResult CorrelativeMatcher::search(const Points2d& points, const MotionPrior& prior,
                                       const LikelihoodField2D& field, double linear_window,
                                       double angular_window) const {
  MatchResult result;
  result.pose = prior.prediction;
  if (points.empty() || field.empty()) {
    result.failure = "empty scan or map";
    return result;
  }
  const double res = field.resolution();
  const int k = field.coarseFactor();
  const int n = static_cast<int>(points.size());
  const double inv_n = 1.0 / n;

  // 1. Angles. The step moves a point at the 90th-percentile range by one cell: the few
  // farthest points may move a little more, which the refinement absorbs, and the search does
  // not slow to a crawl for one distant return.
  std::vector<double> ranges(points.size());
  for (int i = 0; i < n; ++i) ranges[i] = points[i].norm();
  const auto q90 = ranges.begin() + (n * 9) / 10;
  std::nth_element(ranges.begin(), q90, ranges.end());
  double step = options_.angular_step;
  if (step <= 0.0) {
    const double d = std::max(*q90, 2.0 * res);
    step = std::acos(1.0 - res * res / (2.0 * d * d));
  }
  const int n_half = static_cast<int>(std::ceil(angular_window / step));
  const int n_angles = 2 * n_half + 1;
  const int w = static_cast<int>(std::ceil(linear_window / res));
  const double inv_2sxy = 0.5 / (prior.sigma_xy * prior.sigma_xy);
  const double inv_2st = 0.5 / (prior.sigma_theta * prior.sigma_theta);

  std::vector<int> cells(static_cast<std::size_t>(n_angles) * n * 2);
  for (int a = 0; a < n_angles; ++a) {
    const double theta = prior.prediction.theta + (a - n_half) * step;
    const double c = std::cos(theta), s = std::sin(theta);
    int* out = &cells[static_cast<std::size_t>(a) * n * 2];
    for (int i = 0; i < n; ++i) {
      const double x = prior.prediction.x + c * points[i].x() - s * points[i].y();
      const double y = prior.prediction.y + s * points[i].x() + c * points[i].y();
      out[2 * i] = field.cellX(x);
      out[2 * i + 1] = field.cellY(y);
    }
  }

  // 2. Coarse bounds of every block.
  std::vector<Block> blocks;
  const int blocks_per_axis = (2 * w + 1 + k - 1) / k;
  blocks.reserve(static_cast<std::size_t>(n_angles) * blocks_per_axis * blocks_per_axis);
  for (int a = 0; a < n_angles; ++a) {
    const int* c = &cells[static_cast<std::size_t>(a) * n * 2];
    const double angle_cost = (a - n_half) * step * (a - n_half) * step * inv_2st;
    for (int bv = 0; bv < blocks_per_axis; ++bv) {
      const int v0 = -w + bv * k;
      const int dv = nearestToZero(v0, std::min(w, v0 + k - 1));
      for (int bu = 0; bu < blocks_per_axis; ++bu) {
        const int u0 = -w + bu * k;
        const int du = nearestToZero(u0, std::min(w, u0 + k - 1));
        float sum = 0.f;
        for (int i = 0; i < n; ++i) sum += field.pooled(c[2 * i] + u0, c[2 * i + 1] + v0);
        const double prior_max = std::exp(-(du * du + dv * dv) * res * res * inv_2sxy - angle_cost);
        blocks.push_back({static_cast<float>(sum * inv_n * prior_max), a, u0, v0});
      }
    }
  }
  // Visited in decreasing order of bound, popped from a heap: the search usually ends after a
  // few of the thousands of blocks, which a full sort would order for nothing.
  const auto lower = [](const Block& l, const Block& r) { return l.bound < r.bound; };
  std::make_heap(blocks.begin(), blocks.end(), lower);

  // 3. Branch and bound over the blocks.
  double best = -1.0, best_likelihood = 0.0;
  int best_a = n_half, best_u = 0, best_v = 0;
  for (auto end = blocks.end(); end != blocks.begin(); --end) {
    std::pop_heap(blocks.begin(), end, lower);
    const Block& b = *(end - 1);
    if (b.bound <= best) break;
    const int* c = &cells[static_cast<std::size_t>(b.angle) * n * 2];
    const double angle_cost = (b.angle - n_half) * step * (b.angle - n_half) * step * inv_2st;
    for (int v = b.v0; v < std::min(w + 1, b.v0 + k); ++v) {
      for (int u = b.u0; u < std::min(w + 1, b.u0 + k); ++u) {
        float sum = 0.f;
        for (int i = 0; i < n; ++i) sum += field.at(c[2 * i] + u, c[2 * i + 1] + v);
        const double likelihood = sum * inv_n;
        const double score =
            likelihood * std::exp(-(u * u + v * v) * res * res * inv_2sxy - angle_cost);
        if (score > best) {
          best = score;
          best_likelihood = likelihood;
          best_a = b.angle;
          best_u = u;
          best_v = v;
        }
      }
    }
  }
  Pose2d pose{prior.prediction.x + best_u * res, prior.prediction.y + best_v * res,
              normalizeAngle(prior.prediction.theta + (best_a - n_half) * step)};
  result.score = best_likelihood;
  // The score counts the points that land near the map's structure (the pooled field above
  // zero: within a coarse cell of it); a scan that sees much the map has not (a new corridor
  // after a turn, scans far apart) is judged on what the map can say, if that is enough of it.
  {
    const int* c = &cells[static_cast<std::size_t>(best_a) * n * 2];
    int near = 0;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      if (field.pooled(c[2 * i] + best_u, c[2 * i + 1] + best_v) <= 0.f) continue;
      ++near;
      sum += field.at(c[2 * i] + best_u, c[2 * i + 1] + best_v);
    }
    result.overlap = static_cast<double>(near) * inv_n;
    const double on_map = near > 0 ? sum / near : 0.0;
    if (result.overlap < options_.min_overlap || on_map < options_.min_score) {
      result.failure = "score below min_score";
      return result;
    }
  }

  // 4. Gauss-Newton refinement.
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  if (options_.refine) {
    const Pose2d start = pose;
    // sigma of the field, recovered from its cap (3 sigma)^2.
    const double inv_s2 = 9.0 / field.squaredDistanceCap();
    double cost = refineCost(points, pose, prior, field, inv_s2);
    for (int it = 0; it < options_.refine_iterations; ++it) {
      ++result.iterations;
      Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
      Eigen::Vector3d g = Eigen::Vector3d::Zero();
      const double c = std::cos(pose.theta), s = std::sin(pose.theta);
      // Residual r = d / sigma with d^2 the interpolated squared distance f: J = grad(f) /
      // (2 sigma d), r J = grad(f) / (2 sigma^2). f is floored where it vanishes, where the
      // ratio is 0 / 0 but J J^T stays grad(f) grad(f)^T / (4 sigma^2 f).
      const double floor_f = 1e-3 * field.resolution() * field.resolution();
      for (const auto& p : points) {
        Eigen::Vector2d grad;
        const double f = field.squaredDistance(pose * p, &grad);
        if (f >= field.squaredDistanceCap()) continue;
        // d(R p)/dtheta = (-s px - c py, c px - s py).
        const Eigen::Vector3d df(
            grad.x(), grad.y(),
            grad.x() * (-s * p.x() - c * p.y()) + grad.y() * (c * p.x() - s * p.y()));
        h += df * df.transpose() * (0.25 * inv_s2 / std::max(f, floor_f));
        g += df * (0.5 * inv_s2);
      }
      const Eigen::Vector3d wp(1.0 / (prior.sigma_xy * prior.sigma_xy),
                               1.0 / (prior.sigma_xy * prior.sigma_xy),
                               1.0 / (prior.sigma_theta * prior.sigma_theta));
      h += wp.asDiagonal();
      g += Eigen::Vector3d(wp[0] * (pose.x - prior.prediction.x),
                           wp[1] * (pose.y - prior.prediction.y),
                           wp[2] * normalizeAngle(pose.theta - prior.prediction.theta));
      information = h;
      const Eigen::Vector3d delta = -h.ldlt().solve(g);
      bool improved = false;
      double scale = 1.0;
      for (int tries = 0; tries < 3 && !improved; ++tries, scale *= 0.5) {
        const Pose2d candidate{pose.x + scale * delta[0], pose.y + scale * delta[1],
                               normalizeAngle(pose.theta + scale * delta[2])};
        const double candidate_cost = refineCost(points, candidate, prior, field, inv_s2);
        if (candidate_cost < cost) {
          pose = candidate;
          cost = candidate_cost;
          improved = true;
        }
      }
      if (!improved || (scale * delta.head<2>().norm() < 1e-4 && std::abs(scale * delta[2]) < 1e-5))
        break;
    }
    // The refinement only polishes the discrete optimum: a pose that slid out of the
    // neighbourhood of the search's optimum is not trusted.
    if (std::hypot(pose.x - start.x, pose.y - start.y) > 2.0 * res ||
        std::abs(normalizeAngle(pose.theta - start.theta)) > std::max(2.0 * step, 0.02)) {
      pose = start;
    }
    const double variance = std::max(cost, 1e-6) / std::max(1, n - 3);
    result.covariance = covarianceFrom(Eigen::Matrix3d(information / variance));
  }
  result.pose = pose;
  result.ok = true;
  return result;
}

}  // namespace strata::slam
